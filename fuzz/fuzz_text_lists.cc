// libFuzzer program for meniscus::fuzz::text_lists (see fuzz/targets.h).
#include "fuzz/targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size)
{
  return meniscus::fuzz::text_lists(data, size);
}
