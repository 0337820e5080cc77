// The hewmesh command's global operator new: blocks of at least kHugeBlock bytes are marked for
// transparent huge pages (madvise MADV_HUGEPAGE on their whole 2 MiB pages) right after malloc returns
// them; everything else is plain malloc/free. The meshes' per-tet and per-vertex arrays (tens of MB,
// allocated and freed in every pass of the flow and the improvement) otherwise fault in 4 KiB at a
// time, which on a virtual machine costs a noticeable share of the CPU time (measured in
// docs/benchmarks/head_model.md, 2026-12-24). Where THP is off or the call fails the hint is ignored;
// the results never depend on it. Only the executable replaces operator new (a library must not), so
// tests and the Python module keep the default one; operator new[], nothrow and sized delete forward
// here in libstdc++. Left out under AddressSanitizer and ThreadSanitizer, which bring their own.
#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>
#include <new>

#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;
constexpr std::size_t kHugeBlock = 2 * kHugePage;

void advise_huge(void* p, std::size_t n) {
  const auto a = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t lo = (a + kHugePage - 1) & ~(kHugePage - 1), hi = (a + n) & ~(kHugePage - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
}

}  // namespace

void* operator new(std::size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  if (n >= kHugeBlock) advise_huge(p, n);
  return p;
}

void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif
