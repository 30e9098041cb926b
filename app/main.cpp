// armlab: a desktop lab for the 6-DOF arm of the Seed Noid R7F. `armlab --help` lists the
// subcommands.
#include <cstdlib>
#include <iostream>

#if defined(__linux__) && defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#endif

#include "app/command.h"
#include "engine/model/model.h"

namespace armlab::app {
void AddAllCommands(CLI::App& root);
}

namespace {

// The heap on transparent huge pages. A run allocates ~30 MB of small and medium blocks (the
// reference, the learning series, the plots' panels); on a virtual machine each 4 KB page fault
// costs ~12 us (measured here), so `armlab run` on the paper scenario spent ~25 ms of its CPU
// in ~2,200 faults. The heap is grown once by kHeapReserve and advised for huge pages (a hint:
// without THP, or with THP "never", nothing changes), freed blocks stay in it (no trim, no
// per-block mmap), and memory is committed only where it is touched.
void PrepareHeap() {
#if defined(__linux__) && defined(__GLIBC__) && defined(MADV_HUGEPAGE)
  constexpr size_t kHeapReserve = size_t{64} << 20;
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(kHeapReserve));  // large blocks from the heap too
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(4 * kHeapReserve));
  mallopt(M_TOP_PAD, static_cast<int>(kHeapReserve));
  void* probe = std::malloc(size_t{1} << 20);  // more than the start-up heap holds: grows it
  const auto begin = reinterpret_cast<std::uintptr_t>(probe);
  const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
  if (end > first + kHuge) {
    madvise(reinterpret_cast<void*>(first), (end - first) & ~(kHuge - 1), MADV_HUGEPAGE);
  }
  std::free(probe);
#endif
}

}  // namespace

namespace armlab::app {

int RunCommandLine(int argc, char** argv) {
  CLI::App root{"armlab: tracking-control lab for the Seed Noid R7F arm"};
  root.require_subcommand(1);
  AddAllCommands(root);
  SetExitCode(0);
  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = root.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const armlab::ModelError& e) {
    std::cerr << "armlab: " << e.what() << "\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "armlab: " << e.what() << "\n";
    return 2;
  } catch (const RunFailure& e) {
    std::cerr << "armlab: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "armlab: error: " << e.what() << "\n";
    return 1;
  }
  return ExitCode();
}

}  // namespace armlab::app

int main(int argc, char** argv) {
  PrepareHeap();
  armlab::app::SetArguments(argc, argv);
  return armlab::app::RunCommandLine(argc, argv);
}
