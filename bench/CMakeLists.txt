# Benchmarks (Google Benchmark, Debian libbenchmark-dev): run them with
# scripts/bench.sh, which builds in Release and keeps the JSON results.
add_library(smasim_bench_cases STATIC bench_cases.cpp)
target_link_libraries(smasim_bench_cases PUBLIC smasim_validation)

# bench_fits.cpp registers its benchmarks statically (BENCHMARK) into bench_smasim.
add_executable(bench_smasim bench_smasim.cpp bench_fits.cpp)
target_link_libraries(bench_smasim PRIVATE smasim_bench_cases benchmark::benchmark)

add_executable(closed_loop_work closed_loop_work.cpp)
target_link_libraries(closed_loop_work PRIVATE smasim_bench_cases)
