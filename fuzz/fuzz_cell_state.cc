// libFuzzer program for meniscus::fuzz::cell_state (see fuzz/targets.h).
#include "fuzz/targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size)
{
  return meniscus::fuzz::cell_state(data, size);
}
