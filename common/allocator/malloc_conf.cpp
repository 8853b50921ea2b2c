// jemalloc's settings, compiled into every program linked with it (ero_allocator). jemalloc
// reads this symbol at its start; MALLOC_CONF in the environment still overrides it.
//
// dirty_decay_ms: freed pages go back to the system after a second instead of ten, and
// muzzy_decay_ms: at once rather than in a second step. With jemalloc's defaults a server at a
// generation boundary of 10 000 held 85 % more resident memory than with glibc's malloc
// (generation_bench: 24.6 against 13.3 kB per individual); with these, the same as glibc's
// (13.1 kB), and the speed of jemalloc's defaults (docs/performance.md, goal 4).
extern "C" {
// NOLINTNEXTLINE: the name and type are jemalloc's.
extern const char* const malloc_conf;
const char* const malloc_conf = "dirty_decay_ms:1000,muzzy_decay_ms:0";
}
