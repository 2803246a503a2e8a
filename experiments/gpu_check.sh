#!/usr/bin/env bash
# The GPU check: on a machine with an NVIDIA GPU, the test suite on the cuda_ad_* variants
# and the sampler benchmark on cuda_ad_rgb, in under 10 minutes, into one results file.
#
#   bash experiments/gpu_check.sh [results file]     (default results/gpu_check.md)
#
# It sets the project up first (./run setup, with LOWDISC_VARIANT=cuda_ad_rgb so that no
# libLLVM is needed), then runs, each under its own time limit so that the whole stays
# below 10 minutes (570 s of limits):
#   1. nvidia-smi and `lowdisc info --variant cuda_ad_rgb` (which GPU, and does CUDA work);
#   2. the test suite with LOWDISC_TEST_BACKEND=cuda (conftest.py: every Dr.Jit and
#      Mitsuba test on drjit.cuda / cuda_ad_*; it refuses to start without a working GPU);
#   3. experiments/bench_samplers.py --variant cuda_ad_rgb (render time of every sampler
#      against independent, paired rounds), with fewer repeats;
#   4. a 2-spp cuda study on a LocalCluster of one worker per GPU (the study's Dask path
#      with GPU workers).
# Each step's tail and exit status go into the results file; the script's own exit status
# is the first failing step's. Record the result in docs/results.md (section "GPU") and
# in the README's GPU line, with the date, the card and the commit.
set -uo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:-$here/results/gpu_check.md}
mkdir -p "$(dirname "$out")"
export LOWDISC_VARIANT=cuda_ad_rgb
status=0

step() {   # step <title> <seconds> <command...>
    local title=$1 limit=$2; shift 2
    local log; log=$(mktemp)
    local start=$SECONDS
    timeout "$limit" "$@" >"$log" 2>&1
    local rc=$?
    {
        printf '\n## %s\n\n`%s` -> exit %d in %d s (limit %d s)\n\n```\n' \
            "$title" "$*" "$rc" "$((SECONDS - start))" "$limit"
        tail -n 40 "$log"
        printf '```\n'
    } >>"$out"
    rm -f "$log"
    [ "$rc" -ne 0 ] && [ "$status" -eq 0 ] && status=$rc
    return 0
}

cd "$here"
printf '# lowdisc GPU check\n\n%s, commit %s\n' "$(date -u '+%Y-%m-%d %H:%M UTC')" \
    "$(git rev-parse --short HEAD 2>/dev/null || echo unknown)" >"$out"
step "set-up" 120 ./run setup
gpus=$(nvidia-smi -L 2>/dev/null | wc -l)
step "the GPU" 20 bash -c "nvidia-smi --query-gpu=name,memory.total,driver_version \
    --format=csv && .venv/bin/lowdisc info --variant cuda_ad_rgb"
if ! .venv/bin/python -c "import sys; from lowdisc import variants; sys.exit(not variants.cuda_works())"; then
    printf '\nNo working CUDA device here: nothing more to check.\n' >>"$out"
    echo "lowdisc: no working CUDA device on this machine; see $out" >&2
    exit 2
fi
step "tests on cuda_ad_*" 280 env LOWDISC_TEST_BACKEND=cuda .venv/bin/python -m pytest -q \
    -p no:cacheprovider -x --durations=5
step "sampler benchmark on cuda_ad_rgb" 90 .venv/bin/python experiments/bench_samplers.py \
    --variant cuda_ad_rgb --repeats 5 --out results/gpu_bench_samplers
step "the study's Dask path with GPU workers" 60 .venv/bin/lowdisc study --variant cuda_ad_rgb \
    --workers "$(( gpus > 0 ? gpus : 1 ))" --parts patterns --samplers sobol,independent \
    --size 64 --spp 4 --out results/gpu_study --quiet
echo "lowdisc: GPU check written to $out (exit $status)" >&2
exit "$status"
