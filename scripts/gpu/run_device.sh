#!/bin/bash
# The one script for the GPU machine. Builds nothing there: it runs what
# scripts/gpu/snapshot_build.sh built here (build-gpu, carried with .gpu; for
# `ab` also .gpu/base, made by scripts/gpu/base_build.sh from an earlier commit).
#   run (device tool): carry build-gpu and .gpu, command:
#     bash scripts/gpu/run_device.sh [tests] [ab] [cpu_ab] [table2] [bench] [ground_bench] [ground_ab] [ground_profile] [ground_ab] [parameterizations] [samplers] [guidance_eval] [variants] [fusion] [profile] [stall] [mission]
#     (default: tests bench mission)
#   e.g. the CUDA tests and the A/B at the paper's size and at K = 131072:
#     AB_K=2700,131072 AB_T=150 bash scripts/gpu/run_device.sh tests ab
# Writes into $OUT (at most 8 files come back): nvidia-smi.txt, tests.log,
# cuda_bench.txt, cuda_bench.json, mppi_bench.txt, mission.log, mission.tgz.
set -u
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUT=${OUT:-$ROOT/out/gpu}
mkdir -p "$OUT"
export LD_LIBRARY_PATH="$ROOT/.gpu/lib:$ROOT/build-gpu/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export MPPI_PLUGIN_PATH="$ROOT/build-gpu/lib/mppi/plugins"
B="$ROOT/build-gpu"
phases=${*:-tests bench mission}
{ nvidia-smi; nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit --format=csv; } \
  >"$OUT/nvidia-smi.txt" 2>&1
echo "== $(head -c 300 "$OUT/nvidia-smi.txt" | grep -m1 -i driver)"
for phase in $phases; do
  case $phase in
  tests)
    echo "== tests"
    # Tests find the repository and the build where they were built (MPPI_TEST_SOURCE_DIR, _BINARY_DIR).
    [ -e /tmp/mppi-gpu-snapshot ] || ln -s "$ROOT" /tmp/mppi-gpu-snapshot 2>/dev/null
    [ -e /work/main/build-gpu ] || { mkdir -p /work/main 2>/dev/null && ln -s "$B" /work/main/build-gpu 2>/dev/null; }
    # The CUDA tests, then every other test binary of the build (the plugins' CPU/GPU parity tests).
    # TESTS_JOBS binaries at a time (default 1), each in its own log, joined in name order.
    TL=/tmp/mppi_tests_logs; rm -rf "$TL"; mkdir -p "$TL"
    { for t in "$B"/tests/test_* "$B"/plugins/*/*/tests/test_*; do
        [ -x "$t" ] && [ -f "$t" ] && echo "$t"
      done; } | sort -u | xargs -r -P ${TESTS_JOBS:-1} -I{} bash -c \
        'n=$(basename "$1"); case $n in test_cuda_spike|test_cuda_backend) tl=180 ;; *) tl='"${TESTS_TIMEOUT:-120}"' ;; esac
         timeout $tl "$1" --gtest_brief=1 >"'"$TL"'/$n.log" 2>&1; echo "rc=$? ($n)" >>"'"$TL"'/$n.log"' _ {}
    cat "$TL"/*.log >"$OUT/tests.log" 2>&1
    grep -E "^\[  (PASSED|FAILED|SKIPPED) |^\[ (sampler|dynamics|parity|closed)|rc=|Failure|Expected|Which is|error" \
      "$OUT/tests.log" | head -60
    ;;
  bench)
    echo "== cuda_bench sweep"
    timeout 240 "$B/tests/cuda/cuda_bench" --json "$OUT/cuda_bench.json" --cpu-baseline ${BENCH_ARGS:-} \
      >"$OUT/cuda_bench.txt" 2>&1
    echo "rc=$?" >>"$OUT/cuda_bench.txt"
    cat "$OUT/cuda_bench.txt"
    echo "== mppi_bench (YAML pipeline of the 3D POC mission), cuda then cpu"
    mkdir -p "$OUT/mission"
    { for be in cuda cpu; do
        timeout 60 "$B/bin/mppi_bench" "$ROOT/config/forest_3d_poc.yaml" --backend $be --iterations 300 --warmup 30 \
          --json "$OUT/mission/mppi_bench_$be.json"; echo "rc=$?"; done
      timeout 60 "$B/bin/mppi_bench" "$ROOT/config/forest_3d_poc.yaml" --backend cuda --cuda-stage-times \
        --iterations 300 --warmup 30 --json "$OUT/mission/mppi_bench_cuda_stages.json"; echo "rc=$?"
    } >"$OUT/mppi_bench.txt" 2>&1
    tail -40 "$OUT/mppi_bench.txt"
    ;;
  ground_bench)
    # The MPPI comparison task (config/bench_diff_drive_task.yaml): full iteration per K, CUDA backend.
    echo "== ground comparison task, mppi_bench --backend ${GROUND_BACKEND:-cuda}"
    mkdir -p "$OUT/mission"
    for k in $(echo ${GROUND_K:-128,256,512,1024,2048,4096,6144,8192,16384} | tr , ' '); do
      timeout 60 "$B/bin/mppi_bench" "$ROOT/config/bench_diff_drive_task.yaml" --backend ${GROUND_BACKEND:-cuda} \
        --rollouts $k --iterations ${GROUND_ITERS:-500} --warmup 50 ${GROUND_SET:+--set $GROUND_SET} \
        --json "$OUT/mission/ground_bench_$k${GROUND_SET:+_set}.json" \
        >"$OUT/mission/ground_bench_$k.txt" 2>&1; echo "rc=$? K=$k"
      grep -E "^  (iteration|total) " "$OUT/mission/ground_bench_$k.txt"
    done | tee "$OUT/ground_bench.txt"
    ;;
  ground_ab)
    # The comparison task with the rollout and every cost in one kernel (controller.cuda_fuse_costs
    # true, the default) and with the separate kernels (false), interleaved per K.
    echo "== ground comparison task, mppi_bench --backend cuda, cuda_fuse_costs true / false"
    mkdir -p "$OUT/mission"
    for k in $(echo ${GROUND_K:-128,2048,8192,16384} | tr , ' '); do
      for f in true false; do
        timeout 60 "$B/bin/mppi_bench" "$ROOT/config/bench_diff_drive_task.yaml" --backend cuda --rollouts $k \
          --iterations ${GROUND_ITERS:-500} --warmup 50 --set controller.cuda_fuse_costs=$f \
          --set controller.cuda_fuse_costs_max_rollouts=16777216 \
          --json "$OUT/mission/ground_ab_${k}_$f.json" >"$OUT/mission/ground_ab_${k}_$f.txt" 2>&1
        echo "rc=$? K=$k cuda_fuse_costs=$f"
        grep -E "^  (iteration|total) " "$OUT/mission/ground_ab_${k}_$f.txt"
      done
    done | tee "$OUT/ground_ab.txt"
    ;;
  ground_profile)
    # The comparison task on the CUDA backend: stage times, then per-kernel device times (Nsight
    # Compute, clocks left alone) of a few iterations at K = GROUND_PROFILE_K (default 2048).
    k=${GROUND_PROFILE_K:-2048}
    echo "== ground comparison task, stage times and ncu per-kernel times, K=$k"
    timeout 60 "$B/bin/mppi_bench" "$ROOT/config/bench_diff_drive_task.yaml" --backend cuda --cuda-stage-times \
      --rollouts $k --iterations 300 --warmup 30 >"$OUT/ground_stages.txt" 2>&1; echo "rc=$?"
    cat "$OUT/ground_stages.txt"
    NCU=$(command -v ncu || ls /opt/nvidia/nsight-compute/*/ncu 2>/dev/null | head -1)
    timeout ${PROFILE_TIMEOUT:-240} "$NCU" --clock-control none --graph-profiling node --launch-count ${PROFILE_COUNT:-80} \
      --metrics gpu__time_duration.sum,launch__registers_per_thread,smsp__inst_executed.sum --csv \
      "$B/bin/mppi_bench" "$ROOT/config/bench_diff_drive_task.yaml" --backend cuda --rollouts $k --iterations 4 \
      --warmup 2 >"$OUT/ncu_ground.csv" 2>"$OUT/ncu_ground.err"
    echo "rc=$?"; tail -3 "$OUT/ncu_ground.err"
    python3 "$ROOT/scripts/gpu/ncu_summary.py" "$OUT/ncu_ground.csv" | tee "$OUT/ncu_ground_summary.txt"
    ;;
  parameterizations)
    # Every parameterisation, then every sampler with none / smooth / cubic spline, on the paper's
    # problem (scripts/bench_parameterizations.sh), CUDA backend.
    echo "== parameterisations and samplers, mppi_bench --backend cuda"
    { BACKEND=cuda BENCH_OUT="$OUT/parameterizations" timeout 120 bash "$ROOT/scripts/bench_parameterizations.sh" "$B" 1 \
        ${PAR_ITERS:-300}; echo "rc=$?"
      BACKEND=cuda SAMPLERS="gaussian colored nln mixture" BENCH_OUT="$OUT/parameterizations" timeout 150 \
        bash "$ROOT/scripts/bench_parameterizations.sh" "$B" 1 ${PAR_ITERS:-300} none smooth spline-cubic; echo "rc=$?"
    } >"$OUT/parameterizations.txt" 2>&1
    grep -E "^mppi_bench|^== |param|sampler|^  (sample|iteration) |rc=" "$OUT/parameterizations.txt" | head -80
    ;;
  samplers)
    # Every sampler plugin on the paper's problem (scripts/bench_samplers.sh), CUDA backend.
    echo "== samplers, mppi_bench --backend cuda"
    BACKEND=cuda BENCH_OUT="$OUT/samplers" timeout 180 bash "$ROOT/scripts/bench_samplers.sh" "$B" 1 \
      ${SAMPLER_ITERS:-300} >"$OUT/samplers.txt" 2>&1; echo "rc=$?" >>"$OUT/samplers.txt"
    grep -E "^mppi_bench|sampler|^  (sample|iteration) " "$OUT/samplers.txt"
    ;;
  guidance_eval)
    # scripts/eval_guidance.sh on this machine's cores: EVAL_SEEDS trials per case (default 20), the
    # cases of EVAL_CASES ("scenario:densities" pairs, default 3D POC 0.0625 and 0.1, 2D POC 0.0625,
    # 0.1 and 0.12), guidance EVAL_MODES (default "on"; "off on" adds goal_sequence), EVAL_EXTRA for
    # every run (default: the CUDA backend). The cases run at the same time, EVAL_JOBS trials each
    # (default: cores / cases, rounded up), for at most EVAL_TIMEOUT s; the table and the summaries
    # come back.
    W=/tmp/guidance_eval
    rm -rf "$W"; mkdir -p "$W"
    cases=${EVAL_CASES:-3d_poc:0.0625,0.1 2d_poc:0.0625,0.1,0.12}
    n=0; for c in $cases; do n=$((n + $(echo ${c#*:} | tr , ' ' | wc -w))); done
    jobs=${EVAL_JOBS:-$(( ($(nproc) + n - 1) / n ))}
    echo "== guidance_eval: $n cases x ${EVAL_SEEDS:-20} seeds, $jobs trials at a time each ($(date -u +%H:%M:%S))"
    for c in $cases; do
      for d in $(echo ${c#*:} | tr , ' '); do
        (cd "$ROOT" && BIN="$B/bin/mppi_run" OUT="$W" SEEDS=${EVAL_SEEDS:-20} JOBS=$jobs SCENARIOS=${c%%:*} \
          DENSITIES=$d MODES="${EVAL_MODES:-on}" EXTRA="${EVAL_EXTRA:---backend cuda}" NO_TABLE=1 \
          timeout ${EVAL_TIMEOUT:-540} bash scripts/eval_guidance.sh >>"$OUT/guidance_eval_${c%%:*}_$d.log" 2>&1) &
      done
    done
    wait
    echo "== guidance_eval done ($(date -u +%H:%M:%S))"
    python3 "$ROOT/scripts/guidance_table.py" "$W" | tee "$OUT/guidance_table.md"
    (cd "$W" && tar czf "$OUT/guidance_summaries.tgz" $(find . -name summary.json -o -name '*.log' | sort))
    ;;
  variants)
    # scripts/eval_variants.sh on this machine's cores: VARIANT_SEEDS trials per case (default 16,
    # one round), VARIANT_SCENARIOS (default "quad ground"), at most VARIANT_TIMEOUT s; the table
    # and the summaries come back.
    W=/tmp/variants_eval
    rm -rf "$W"; mkdir -p "$W"
    end=$((SECONDS + ${VARIANT_TIMEOUT:-500}))
    for sc in ${VARIANT_SCENARIOS:-quad ground}; do
      left=$((end - SECONDS)); [ $left -gt 20 ] || break
      (cd "$ROOT" && BIN="$B/bin/mppi_run" OUT="$W" SEEDS=${VARIANT_SEEDS:-16} JOBS=$(nproc) SCENARIOS=$sc \
        timeout $left bash scripts/eval_variants.sh >>"$OUT/variants.log" 2>&1)
    done
    python3 "$ROOT/scripts/variants_table.py" "$W" | tee "$OUT/variants_table.md"
    (cd "$W" && tar czf "$OUT/variants_summaries.tgz" $(find . -name summary.json -o -name '*.log' | sort))
    ;;
  fusion)
    # The same sizes with controller.cuda_fusion on and off (auto switches at K = 16384).
    echo "== cuda_bench, fused kernels on / off"
    for f in on off; do
      timeout 120 "$B/tests/cuda/cuda_bench" --fusion $f --rollouts ${FUSION_K:-256,2700,8192,32768,131072,1048576} \
        --horizons 150 --reps 200 >"$OUT/bench_fusion_$f.txt" 2>&1; echo "rc=$?" >>"$OUT/bench_fusion_$f.txt"
      cat "$OUT/bench_fusion_$f.txt"
    done
    ;;
  ab)
    # The same sizes from the earlier build (.gpu/base: scripts/gpu/base_build.sh [commit]) and
    # from this one, alternating, on the same machine; then this build with the noise drawn in
    # the chain (cuda_bench --no-presample: controller.cuda_presample false) to attribute a change.
    # AB_BASE_ENV: environment for the base runs (13f90ed reads its test switches from the
    # environment, e.g. AB_BASE_ENV=MPPI_CUDA_NO_PRESAMPLE=1).
    echo "== A/B: base (.gpu/base, $(cat "$ROOT/.gpu/base/COMMIT" 2>/dev/null)) vs this build," \
         "K ${AB_K:-2700,131072}, T ${AB_T:-150}"
    mkdir -p "$OUT/ab"
    BASE="$ROOT/.gpu/base"
    args="--rollouts ${AB_K:-2700,131072} --horizons ${AB_T:-150} --reps ${AB_REPS:-400}"
    for r in 1 2 3; do
      env -u MPPI_PLUGIN_PATH LD_LIBRARY_PATH="$ROOT/.gpu/lib:$BASE/lib" ${AB_BASE_ENV:-} timeout 120 \
        "$BASE/tests/cuda_bench" $args >"$OUT/ab/base_$r.txt" 2>&1
      timeout 120 "$B/tests/cuda/cuda_bench" $args >"$OUT/ab/new_$r.txt" 2>&1
      timeout 120 "$B/tests/cuda/cuda_bench" $args --no-presample >"$OUT/ab/nopresample_$r.txt" 2>&1
      # AB_VARIANTS: more runs of this build, one per ';'-separated set of cuda_bench
      # arguments (e.g. "--no-graph;--fusion on").
      IFS=';' read -r -a variants <<<"${AB_VARIANTS:-}"
      for v in ${variants[@]+"${variants[@]}"}; do
        [ -n "$v" ] || continue
        timeout 120 "$B/tests/cuda/cuda_bench" $args $v >"$OUT/ab/$(echo "$v" | tr -c 'A-Za-z0-9\n' _)_$r.txt" 2>&1
      done
    done
    for f in "$OUT"/ab/*.txt; do echo "-- $(basename "$f")"; grep -E "^ +[0-9]+ +[0-9]+ \|" "$f"; done | tee "$OUT/ab.txt"
    tar czf "$OUT/ab.tgz" -C "$OUT" ab && rm -rf "$OUT/ab"
    ;;
  profile)
    # Per-kernel device times (Nsight Compute, clocks left alone), K = 2700 and 131072 at T = 150.
    echo "== ncu per-kernel times"
    NCU=$(command -v ncu || ls /opt/nvidia/nsight-compute/*/ncu 2>/dev/null | head -1)
    timeout ${PROFILE_TIMEOUT:-240} "$NCU" --clock-control none --graph-profiling node --launch-count ${PROFILE_COUNT:-80} --metrics ${PROFILE_METRICS:-gpu__time_duration.sum,launch__registers_per_thread,dram__throughput.avg.pct_of_peak_sustained_elapsed,sm__throughput.avg.pct_of_peak_sustained_elapsed,smsp__inst_executed.sum,l1tex__data_pipe_lsu_wavefronts_mem_lg.sum} \
      --csv "$B/tests/cuda/cuda_bench" --rollouts ${PROFILE_K:-2700,131072} --horizons 150 --reps 3 --warmup 2 \
      >"$OUT/ncu.csv" 2>"$OUT/ncu.err"
    echo "rc=$?"; tail -3 "$OUT/ncu.err"
    python3 "$ROOT/scripts/gpu/ncu_summary.py" "$OUT/ncu.csv" | tee "$OUT/ncu_summary.txt"
    ;;
  stall)
    # Where one kernel's warps wait (Nsight Compute sections), default the K = 2700 rollout.
    echo "== ncu warp states of ${STALL_KERNEL:-quad_euler_rollout}"
    NCU=$(command -v ncu || ls /opt/nvidia/nsight-compute/*/ncu 2>/dev/null | head -1)
    timeout ${PROFILE_TIMEOUT:-240} "$NCU" --clock-control none --graph-profiling node -k "regex:${STALL_KERNEL:-quad_euler_rollout}" \
      --launch-count 1 --section WarpStateStats --section SchedulerStats --section ComputeWorkloadAnalysis \
      --section LaunchStats --section Occupancy "$B/tests/cuda/cuda_bench" --rollouts ${STALL_K:-2700} --horizons 150 \
      --reps 3 --warmup 2 >"$OUT/stall.txt" 2>&1
    echo "rc=$?"; grep -v "^==PROF==" "$OUT/stall.txt" | grep -E "Stall|Warp Cycles|Issued|Eligible|Active Warps|No Eligible|Duration|Registers|Executed Ipc|Theoretical Occ|Achieved Occ|rollout" | head -60
    ;;
  cpu_ab)
    # mppi_bench on the CPU backend (the 3D POC pipeline, K 2700, T 150), the earlier build
    # (.gpu/base/bin with its own configs in .gpu/base/config) and this one alternating, with
    # CPU_AB_THREADS threads (default 2, the CI machine's cores) and with all cores.
    echo "== CPU A/B: mppi_bench base ($(cat "$ROOT/.gpu/base/COMMIT" 2>/dev/null)) vs this build"
    mkdir -p "$OUT/cpu_ab"
    BASE="$ROOT/.gpu/base"
    for th in ${CPU_AB_THREADS:-2} 0; do
      for r in 1 2 3; do
        env MPPI_PLUGIN_PATH="$BASE/lib/mppi/plugins" LD_LIBRARY_PATH="$ROOT/.gpu/lib:$BASE/lib" timeout 90 \
          "$BASE/bin/mppi_bench" "$BASE/config/forest_3d_poc.yaml" --backend cpu --threads $th --iterations 300 \
          --warmup 30 --json "$OUT/cpu_ab/base_t${th}_$r.json" >"$OUT/cpu_ab/base_t${th}_$r.txt" 2>&1
        timeout 90 "$B/bin/mppi_bench" "$ROOT/config/forest_3d_poc.yaml" --backend cpu --threads $th --iterations 300 \
          --warmup 30 --json "$OUT/cpu_ab/new_t${th}_$r.json" >"$OUT/cpu_ab/new_t${th}_$r.txt" 2>&1
      done
    done
    for f in "$OUT"/cpu_ab/*.txt; do echo "-- $(basename "$f")"; grep -E "^  (iteration|total|rollout|cost) " "$f"; done \
      | tee "$OUT/cpu_ab.txt"
    tar czf "$OUT/cpu_ab.tgz" -C "$OUT" cpu_ab && rm -rf "$OUT/cpu_ab"
    ;;
  table2)
    # Table II: TABLE2_N trials (seeds 1..N) of each of the four scenarios, all four at once,
    # backend TABLE2_BACKEND (default cuda), the trial table of each.
    echo "== Table II: ${TABLE2_N:-5} trials each, backend ${TABLE2_BACKEND:-cuda}"
    mkdir -p "$OUT/mission"
    for s in 2d_foc 2d_poc 3d_foc 3d_poc; do
      ( timeout ${TABLE2_TIMEOUT:-300} "$B/bin/mppi_run" "$ROOT/config/forest_$s.yaml" --backend ${TABLE2_BACKEND:-cuda} \
          --trials ${TABLE2_N:-5} --jobs ${TABLE2_N:-5} --seed 1 --no-plots --output "$OUT/mission/table2_$s" \
          >"$OUT/mission/table2_$s.log" 2>&1; echo "rc=$?" >>"$OUT/mission/table2_$s.log" ) &
    done
    wait
    for s in 2d_foc 2d_poc 3d_foc 3d_poc; do echo "-- $s"; tail -16 "$OUT/mission/table2_$s.log"; done \
      | tee "$OUT/table2.txt"
    find "$OUT/mission" -name trajectory.csv -delete; find "$OUT/mission" -name timing.csv -delete
    find "$OUT/mission" -name '*.grid' -delete
    ;;
  mission)
    echo "== 3D POC mission, 3 trials per backend"
    mkdir -p "$OUT/mission"
    { for be in cuda cpu; do
        timeout ${MISSION_TIMEOUT:-120} "$B/bin/mppi_run" "$ROOT/config/forest_3d_poc.yaml" --backend $be --trials 3 \
          --jobs 3 --no-plots --output "$OUT/mission/$be"; echo "rc=$? ($be)"; done; } >"$OUT/mission.log" 2>&1
    tail -60 "$OUT/mission.log"
    ;;
  esac
done
# Everything under mission/ (summaries, metrics, bench JSON) as one file.
if [ -d "$OUT/mission" ]; then
  tar czf "$OUT/mission.tgz" -C "$OUT" mission && rm -rf "$OUT/mission"
fi
# At most 8 files come back: the summaries as they are, everything else in one archive per
# invocation (rest.tgz, then rest2.tgz, ... when one call runs this script several times).
(cd "$OUT" && keep="tests.log ground_bench.txt ab.txt cpu_ab.txt table2.txt cuda_bench.txt mppi_bench.txt mission.log" &&
  rest=$(ls | grep -v -x -F -f <(tr ' ' '\n' <<<"$keep") | grep -v -E '^rest[0-9]*\.tgz$') &&
  name=rest.tgz && n=1 && while [ -e "$name" ]; do n=$((n + 1)); name=rest$n.tgz; done &&
  if [ -n "$rest" ]; then tar czf "$name" $rest && rm -rf $rest; fi)
ls -la "$OUT"
