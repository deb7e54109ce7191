#!/usr/bin/env bash
# Builds the FFTW comparison program (bench/fftw_bench.c, FFTW_MEASURE, out of place) into
# target/fftw_bench (double) and target/fftw_bench_f32 (single, -DSINGLE), installing
# libfftw3-dev with apt if it is missing. Then
#   target/release/snwfc-bench --fftw target/fftw_bench
# times FFTW in the same run as our FFT (the c32 rows use the _f32 program beside it).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -f /usr/include/fftw3.h ]; then
  apt-get install -y libfftw3-dev || { apt-get update && apt-get install -y libfftw3-dev; }
fi
mkdir -p target
gcc -O3 -march=native -o target/fftw_bench bench/fftw_bench.c -lfftw3_threads -lfftw3 -lm -lpthread
gcc -O3 -march=native -DSINGLE -o target/fftw_bench_f32 bench/fftw_bench.c -lfftw3f_threads -lfftw3f -lm -lpthread
echo "built target/fftw_bench and target/fftw_bench_f32"
