# Thin command-line tools: flags, wiring and output only; all logic lives in
# the library. Binaries land in build/bin/.
dynojepp_add_app(dynojepp_bench_estimation dynojepp_bench_estimation.cc)
