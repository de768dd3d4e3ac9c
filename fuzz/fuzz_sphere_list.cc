// libFuzzer program for meniscus::fuzz::sphere_list (see fuzz/targets.h).
#include "fuzz/targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size)
{
  return meniscus::fuzz::sphere_list(data, size);
}
