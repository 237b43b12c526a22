// Timed driver for `hepaflow sensitivity` (issue 18): samples per second on one core, and the wall time
// on 1 and 2 MPI ranks (one thread each) with the speed-up and whether the files are the same bytes.
// The model is the Olufsen group's 9-vessel case (sample_data/benchmarks/olufsen_9_vessel) with its
// trees' length-to-radius ratio lrr and its vessels' stiffness k3 free, Sobol with N base points, each
// run for a fixed number of periods (so that every sample costs the same).
// Run: build/bench/bench_sensitivity [sample_data] [--hepaflow build/app/hepaflow] [--samples 16]
//      [--periods 4]
// Wall time of whole processes: the MPI start-up (about 0.1-0.3 s) is part of what a user waits for.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

std::string read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Runs `command` through the shell and returns its wall time in seconds, or a negative number if it failed.
double timed(const std::string& command) {
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system(command.c_str());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return status == 0 ? seconds : -1.0;
}

bool same_files(const fs::path& a, const fs::path& b) {
  for (const char* name : {"samples.csv", "sobol.csv", "distributions.csv"}) {
    if (read_file(a / name) != read_file(b / name)) return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path sample_data = "sample_data";
  std::string hepaflow = "build/app/hepaflow";
  int samples = 16, periods = 4;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--hepaflow" && i + 1 < argc) {
      hepaflow = argv[++i];
    } else if (arg == "--samples" && i + 1 < argc) {
      samples = std::atoi(argv[++i]);
    } else if (arg == "--periods" && i + 1 < argc) {
      periods = std::atoi(argv[++i]);
    } else {
      sample_data = arg;
    }
  }
  const fs::path bench = sample_data / "benchmarks" / "olufsen_9_vessel";
  const fs::path dir =
      fs::temp_directory_path() / ("hepaflow_bench_sensitivity_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "ranges.toml")
      << "[[parameter]]\nkey = \"outlet.lrr\"\nmin = 30\nmax = 70\n\n"
         "[[parameter]]\nkey = \"wall.k3_g_per_cm_s2\"\nmin = 2e5\nmax = 8e5\n";
  const int n_runs = samples * (2 + 2);  // Sobol: N·(k + 2) runs, k = 2
  const std::string common = " sensitivity --network " + (bench / "network.json").string() + " --params " +
                             (bench / "params.toml").string() + " --inflow " +
                             (bench / "inflow.csv").string() + " --ranges " + (dir / "ranges.toml").string() +
                             " --method sobol --samples " + std::to_string(samples) + " --periods " +
                             std::to_string(periods) + " --threads 1 --quiet > /dev/null 2>&1";

  std::printf("sensitivity: 9-vessel case, Sobol, N = %d (%d solver runs of %d periods)\n", samples, n_runs,
              periods);
  const double one_core = timed(hepaflow + common + " --output " + (dir / "plain").string());
  if (one_core < 0.0) {
    std::fprintf(stderr, "bench_sensitivity: %s failed\n", hepaflow.c_str());
    return 1;
  }
  std::printf("  one process, one thread   wall %7.2f s   %6.2f samples per second\n", one_core,
              n_runs / one_core);

  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) {
    std::printf("  mpirun not found: the 1- and 2-rank runs are not made (install openmpi-bin)\n");
  } else {
    std::string mpirun = "mpirun --oversubscribe";
    if (::geteuid() == 0) mpirun += " --allow-run-as-root";
    const double one_rank =
        timed(mpirun + " -n 1 " + hepaflow + common + " --output " + (dir / "r1").string());
    const double two_ranks =
        timed(mpirun + " -n 2 " + hepaflow + common + " --output " + (dir / "r2").string());
    if (one_rank < 0.0 || two_ranks < 0.0) {
      std::fprintf(stderr, "bench_sensitivity: the mpirun runs failed\n");
      return 1;
    }
    std::printf("  mpirun -n 1, one thread   wall %7.2f s   %6.2f samples per second\n", one_rank,
                n_runs / one_rank);
    std::printf("  mpirun -n 2, one thread   wall %7.2f s   %6.2f samples per second   speed-up %.2fx\n",
                two_ranks, n_runs / two_ranks, one_rank / two_ranks);
    std::printf("  files of 1 and 2 ranks and of the plain run: %s\n",
                same_files(dir / "r1", dir / "r2") && same_files(dir / "plain", dir / "r1") ? "identical"
                                                                                            : "DIFFERENT");
  }
  fs::remove_all(dir);
  return 0;
}
