#pragma once
// Transparent huge pages for malloc, for the tools whose libraries grow to hundreds of MB
// (mmm-sim, mmm-frontier, mmm-merge). A growing Environment Library touches fresh memory on every
// add (its MeshTables are kept); on a virtual machine each 4 KB page's first touch is a costly
// fault: 0.6-0.9 of 2.4-2.9 ms per add at 1,000 polytopes on the 2-core CI machine
// (BENCHMARKS.md, issue 4). glibc (2.35 and later) backs malloc with huge pages when the tunable
// glibc.malloc.hugetlb=1 is set, but reads its tunables only when a process starts.

namespace mmm {

// Call first in main(). Runs this program again (execv of /proc/self/exe, the same arguments and
// descriptors, nothing read or written yet) with glibc.malloc.hugetlb=1 added to GLIBC_TUNABLES,
// unless: it already ran so (MMM_HUGE_PAGE_MALLOC is set, by this call or by the user:
// MMM_HUGE_PAGE_MALLOC=0 turns it off), GLIBC_TUNABLES already names the tunable, the kernel's
// THP mode is "never", or the build is sanitized. When execv fails, returns and the program goes on
// with malloc as it is: the only difference is speed.
void useHugePageMalloc(char** argv);

}  // namespace mmm
