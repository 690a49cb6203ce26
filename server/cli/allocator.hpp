#pragma once
// The allocator settings of our long-running processes (the server and the benchmarks, which
// must measure what the server does). A recognition allocates and frees a few MB per ISM
// (voted poses, bins); with glibc's defaults the freed top of the heap goes back to the system
// after every request and is faulted in, page by page, on the next one. Measured with
// bench_recognition: a full story_1 snapshot 24 -> 14 ms, the 6-object partial 17 -> 9 ms.
// Allocations above 32 MB are still mapped and unmapped on their own, and the HTTP server
// still trims the heap after a large exchange (http_server.cpp), so a hostile request's peak
// is not kept.
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace asr::server {

inline void keep_freed_memory_for_reuse() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
}

}  // namespace asr::server
