#pragma once
#include <time.h>
#include <cstdio>
#include <cstdlib>
namespace djprof {
inline double Now() { timespec t; clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t); return t.tv_sec * 1e3 + t.tv_nsec * 1e-6; }
struct Acc { const char* name; double ms = 0; long n = 0; ~Acc() { if (std::getenv("DJ_PROF")) std::fprintf(stderr, "PROF %-20s %10.2f ms %8ld calls\n", name, ms, n); } };
struct Scope { Acc& a; double t0; explicit Scope(Acc& acc) : a(acc), t0(Now()) {} ~Scope() { a.ms += Now() - t0; ++a.n; } };
}
#define DJPROF(var, label) static djprof::Acc var{label}; djprof::Scope var##_scope(var)
