// The two encodings of a periodic cell's exact state: the text of PeriodicCell::serialize /
// deserialize (cell files, doc/formats.md) against the binary image of PeriodicCell::pack /
// unpack (migration of DEM cells between MPI ranks and checkpoints). A repartition of the mesh
// packs and unpacks every cell of a rank, so this is the cost a repartition pays per Gauss point.
// Scene: the throughput scene (benchmarks/throughput_scene.h) at 400 grains, dry and wet (w = 1 %),
// after its 2000 steps of shear; times are medians of 9 rounds of 50 calls, processor time.
// Usage: bench_cell_image OUT.json
#include <cstdio>
#include <vector>

#include "benchmarks/output_argument.h"
#include "benchmarks/throughput_scene.h"
#include "benchmarks/timing.h"
#include "dem/io.h"

using namespace meniscus;
using namespace meniscus::dem;

namespace
{
/// Median over rounds of the processor time of one call of `f` [s].
template <class F>
double time_per_call(F &&f)
{
  constexpr int rounds = 9, repetitions = 50;
  std::vector<double> t;
  for (int k = 0; k < rounds; ++k)
    {
      const double t0 = bench::cpu_seconds();
      for (int r = 0; r < repetitions; ++r)
        f();
      t.push_back((bench::cpu_seconds() - t0) / repetitions);
    }
  return bench::median(t);
}
} // namespace

int main(int argc, char **argv)
{
  if (argc != 2 || !bench::output_argument_ok(argv[0], argv[1], "OUT.json"))
    return 2;
  const PeriodicCell prepared = bench::prepared_scene(400);
  std::vector<io::Json> rows;
  std::printf("%5s %7s %12s %12s %14s %12s %12s %14s\n", "w", "pairs", "text bytes", "serialize", "deserialize",
              "image bytes", "pack", "unpack");
  for (const double w : {0.0, 0.01}) // the wet scene's water content
    {
      const PeriodicCell c = bench::warmed_up_scene(prepared, w > 0.0);
      const std::string text = c.serialize();
      std::vector<char> image;
      c.pack(image);
      const double t_serialize   = time_per_call([&] { (void)c.serialize(); });
      const double t_deserialize = time_per_call([&] {
        PeriodicCell d;
        d.deserialize(text, "text");
      });
      const double t_pack = time_per_call([&] {
        std::vector<char> b;
        c.pack(b);
      });
      const double t_unpack = time_per_call([&] {
        PeriodicCell d;
        std::size_t  at = 0;
        d.unpack(image, at);
      });
      std::printf("%5.2f %7zu %12zu %10.3f ms %12.3f ms %12zu %10.4f ms %12.4f ms\n", w, c.pairs().size(), text.size(),
                  1e3 * t_serialize, 1e3 * t_deserialize, image.size(), 1e3 * t_pack, 1e3 * t_unpack);
      io::Json j;
      j.set("water_content", w);
      j.set("n_grains", static_cast<long>(c.grains.size()));
      j.set("list_pairs", static_cast<long>(c.pairs().size()));
      j.set("text_bytes", static_cast<long>(text.size()));
      j.set("serialize_s", t_serialize);
      j.set("deserialize_s", t_deserialize);
      j.set("image_bytes", static_cast<long>(image.size()));
      j.set("pack_s", t_pack);
      j.set("unpack_s", t_unpack);
      j.set("text_over_image_time", (t_serialize + t_deserialize) / (t_pack + t_unpack));
      rows.push_back(j);
    }
  io::Json out;
  out.set("benchmark", "cell_image");
  out.set("scene", "the dem_throughput scene at 400 grains (p0 = 1 kPa, D in [1, 2] mm), dry and wet (w = 1 %), "
                   "after its 2000 steps of shear");
  out.set("timing", "median of 9 rounds of 50 calls, processor time of the process");
  out.set("results", rows);
  bench::write_results(argv[1], out);
  return 0;
}
