// Replays every input of tests/robustness/corpus/<target>/ (fuzzing seeds and every crash the
// fuzzer found, see fuzz/run.sh) through the same entry points as the libFuzzer programs, in the
// normal build: a fixed reader stays fixed without clang. The targets abort on a contract
// violation; here each input must also end either accepted or with an InputError.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "fuzz/targets.h"

namespace
{
int replay(const std::string &target, int (*entry)(const std::uint8_t *, std::size_t))
{
  int n = 0;
  for (const auto &f : std::filesystem::directory_iterator(std::string(MENISCUS_CORPUS) + "/" + target))
    {
      std::ifstream is(f.path(), std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
      SCOPED_TRACE(f.path().string());
      EXPECT_EQ(entry(reinterpret_cast<const std::uint8_t *>(bytes.data()), bytes.size()), 0);
      ++n;
    }
  return n;
}
} // namespace

TEST(Corpus, CellStates) { EXPECT_GE(replay("cell_state", meniscus::fuzz::cell_state), 3); }
TEST(Corpus, SphereLists) { EXPECT_GE(replay("sphere_list", meniscus::fuzz::sphere_list), 3); }
TEST(Corpus, TextLists) { EXPECT_GE(replay("text_lists", meniscus::fuzz::text_lists), 2); }

// The crashes found by the fuzzer are refused now, with a message naming the cause.
TEST(Corpus, FoundCrashesAreRefused)
{
  for (const char *target : {"cell_state", "sphere_list"})
    for (const auto &f : std::filesystem::directory_iterator(std::string(MENISCUS_CORPUS) + "/" + target))
      {
        if (f.path().filename().string().rfind("crash-", 0) != 0)
          continue;
        meniscus::dem::PeriodicCell c;
        std::ifstream is(f.path(), std::ios::binary);
        try
          {
            if (std::string(target) == "cell_state")
              c.load(f.path().string());
            else
              meniscus::dem::read_sphere_list(c, is, f.path().string(), 2600.0);
            ADD_FAILURE() << f.path() << " was accepted";
          }
        catch (const meniscus::dem::InputError &e)
          {
            EXPECT_NE(std::string(e.what()).find("the largest diameter"), std::string::npos) << e.what();
          }
      }
}
