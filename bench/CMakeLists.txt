# Google Benchmark executables; results go to docs/ (see docs/BENCHMARKS.md for the commands).
find_package(benchmark REQUIRED)
