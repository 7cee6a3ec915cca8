# Timing budgets: what each task may cost on the robot (firmware) or on the server, and where the figure
# that is compared with it comes from. `make budget` (tools/budget/run) measures every task here, prints
# one table (task, kind, budget, measured, margin, OK/OVER) and exits 1 when a budget is exceeded.
# See docs/budget.md.
#
# Fields of a task:
#   name     unique, dotted (group.task.variant)
#   group    firmware | server | bus
#   kind     host_timing   wall-clock time on this machine, scaled by --target's factor; `stat` says
#                          which statistic is compared (median or p99); never run by CI
#            instructions  instruction count of the Cortex-M4 image under qemu -icount (deterministic)
#            size          bytes of the Cortex-M4 image (deterministic)
#            model         the CAN timing model (bench-budget, deterministic)
#            sim           a figure of the short simulation run that does not depend on the clock
#   stat     host_timing only: median | p99
#   unit     the unit of budget and measured value
#   budget   the largest acceptable value (> 0)
#   measure  where the value comes from:
#              {from: bench, program: P, line: L, [scale: S], [args: [...]]}
#                 P (a program in BUILD/bin, or an absolute path) is run `repeats` times with
#                 MUITARE_BENCH_ONLY=L; each run's "BENCH L <value>" is one sample; median and p99 are
#                 taken over the runs, times S
#              {from: mcu, line: L, [scale: S]}   a BENCH line of firmware/mcu/run (one run, deterministic)
#              {from: model, program: P, line: L, [args: [...]], [scale: S]}   one run of P
#              {from: sim, path: a.b.c, [reduce: max], [scale: S]}   a number in the short run's
#                 summary.json; `x[*].y` takes y of every element of list x and reduces them (max)
#   comment  where the budget comes from
version: 1

# Host timings are taken as the median and p99 over this many runs of each bench program.
repeats: 11

# The short simulation run for planner, merge, firmware-task and bus figures (muitare-sim run).
sim:
  world: campus-patch
  agents: 3
  strategy: mui-tare
  seed: 1
  time_cap_s: 60

# CPU classes for --target CLASS: host timings of the tasks in `groups` (default: firmware and server)
# are multiplied by `factor`, how much slower a single core of that class is than one of this machine
# (an AMD EPYC Zen 5 core at 2.1 GHz, shared with other builds). The factors are rough single-core
# ratios from published benchmark scores (Geekbench 6 single-core, CoreMark/MHz x clock), rounded up
# to stay conservative; they are not measured here. To know, run the same bench programs on the device
# (docs/budget.md, "On real hardware"). Classes that only make sense as an agent's computer scale only
# the firmware rows: nobody runs the server there.
target_classes:
  host:
    factor: 1.0
    comment: this machine, figures as measured (a shared machine, so upper bounds)
  x86-laptop:
    factor: 1.5
    comment: a mobile x86 core (Core i5/i7 U-series, Ryzen 5/7 U); close to this core, slower when throttled
  jetson-orin:
    factor: 3.5
    comment: Jetson Orin Nano / NX, Cortex-A78AE at 1.5-2.0 GHz, about a third of a desktop core per thread
  cortex-a76:
    factor: 3.0
    comment: Raspberry Pi 5 class, Cortex-A76 at 2.4 GHz
  cortex-a72:
    factor: 7.0
    groups: [firmware]
    comment: Raspberry Pi 4 class, Cortex-A72 at 1.5-1.8 GHz, small caches, LPDDR4; an agent computer
  jetson-nano:
    factor: 8.0
    groups: [firmware]
    comment: Jetson Nano (2019), Cortex-A57 at 1.43 GHz; an agent computer
  cortex-a53:
    factor: 12.0
    groups: [firmware]
    comment: Raspberry Pi 3 / Zero 2 class, in-order Cortex-A53 at 1.2-1.4 GHz; the slowest agent computer considered

tasks:
  # ---------------------------------------------------------------- firmware, host (muitare-agent on Linux)
  - name: fw.downsample.chunk
    group: firmware
    kind: host_timing
    stat: median
    unit: us
    budget: 180
    measure: {from: bench, program: bench-fw, line: fw.downsample, scale: 0.256}  # ns/point x 256 points per chunk / 1000
    comment: >
      A VLP-16 at 10 Hz delivers 28,800 points per scan in 256-point chunks (kMaxChunkPoints), one
      chunk every 0.89 ms; downsampling may take 20 % of that interval, leaving the rest to the link
      (500 Hz), control (50 Hz) and keyframe tasks.
  - name: fw.downsample.chunk.p99
    group: firmware
    kind: host_timing
    stat: p99
    unit: us
    budget: 450
    measure: {from: bench, program: bench-fw, line: fw.downsample, scale: 0.256}
    comment: half of the 0.89 ms chunk interval, so a slow chunk never delays the next one
  - name: fw.downsample.scan
    group: firmware
    kind: host_timing
    stat: median
    unit: us
    budget: 20000
    measure: {from: bench, program: bench-fw, line: fw.downsample_scan}
    comment: 20 % of the 100 ms scan period (10 Hz scans), the same share as per chunk
  - name: fw.keyframe_encode
    group: firmware
    kind: host_timing
    stat: median
    unit: us
    budget: 5000
    measure: {from: bench, program: bench-fw, line: fw.keyframe_encode}
    comment: >
      Quantize and encode a full 1024-point keyframe (7 chunks with CRC); at most one keyframe per
      scan, so 5 % of the 100 ms scan period.
  - name: fw.control_step
    group: firmware
    kind: host_timing
    stat: median
    unit: us
    budget: 200
    measure: {from: bench, program: bench-fw, line: fw.control_step, scale: 0.001}  # ns -> us
    comment: >
      Pure pursuit at 50 Hz; tasks run in turn on one loop, so a control step must stay far below the
      2 ms link period: 10 % of it.
  - name: fw.control_step.sim.p99
    group: firmware
    kind: host_timing
    stat: p99
    unit: us
    budget: 200
    measure: {from: sim, path: "firmware[*].tasks.control.p99_us", reduce: max}
    comment: the scheduler's per-call p99 of the control task in the short run (worst agent); 10 % of the link period
  - name: fw.link_poll.sim.p99
    group: firmware
    kind: host_timing
    stat: p99
    unit: us
    budget: 400
    measure: {from: sim, path: "firmware[*].tasks.link.p99_us", reduce: max}
    comment: >
      The link task (CAN receive, ISO-TP, heartbeat) every 2 ms; 20 % of its period. Per-call p99 of
      the scheduler in the short run (worst agent); bench-fw has no link-poll figure.
  - name: fw.keyframe_task.sim.p99
    group: firmware
    kind: host_timing
    stat: p99
    unit: us
    budget: 1000
    measure: {from: sim, path: "firmware[*].tasks.keyframe.p99_us", reduce: max}
    comment: the keyframe task every 10 ms (select, queue, hand a chunk to ISO-TP); 10 % of its period

  # ---------------------------------------------------------------- firmware, Cortex-M4 (qemu -icount)
  - name: fw.mcu.downsample.point
    group: firmware
    kind: instructions
    unit: instr
    budget: 100
    measure: {from: mcu, line: fw.mcu.downsample}
    comment: >
      Instructions per point (firmware/mcu/run's own limit). 28,800 points x 100 = 2.9 M instructions
      per scan, at about 1.3 cycles per instruction 22 ms of a 168 MHz M4: under a quarter of the
      100 ms scan period, with room for flash wait states.
  - name: fw.mcu.downsample.chunk
    group: firmware
    kind: instructions
    unit: instr
    budget: 25600
    measure: {from: mcu, line: fw.mcu.downsample, scale: 256}
    comment: 100 instructions per point x 256 points per chunk (0.2 ms at 168 MHz of a 0.89 ms chunk interval)
  - name: fw.mcu.downsample.scan
    group: firmware
    kind: instructions
    unit: instr
    budget: 2880000
    measure: {from: mcu, line: fw.mcu.downsample, scale: 28800}
    comment: 100 instructions per point x 28,800 points per VLP-16 scan
  - name: fw.mcu.end_of_scan
    group: firmware
    kind: instructions
    unit: instr
    budget: 20000
    measure: {from: mcu, line: fw.mcu.end_of_scan}
    comment: keyframe selection and quantization once per scan; 0.15 ms at 168 MHz
  - name: fw.mcu.keyframe_encode.chunk
    group: firmware
    kind: instructions
    unit: instr
    budget: 100000
    measure: {from: mcu, line: fw.mcu.keyframe_task_max}
    comment: >
      The keyframe task's longest call (encoding one 160-point chunk with its CRC) every 10 ms:
      0.8 ms at 168 MHz and 1.3 cycles per instruction, 8 % of its period.
  - name: fw.mcu.control_step
    group: firmware
    kind: instructions
    unit: instr
    budget: 2000
    measure: {from: mcu, line: fw.mcu.control_step}
    comment: firmware/mcu/run's own limit; 15 us at 168 MHz, 0.1 % of the 20 ms control period
  - name: fw.mcu.link_poll
    group: firmware
    kind: instructions
    unit: instr
    budget: 50000
    measure: {from: mcu, line: fw.mcu.link_poll_max}
    comment: >
      The link task's longest call (path reception over ISO-TP) every 2 ms: 0.39 ms at 168 MHz and
      1.3 cycles per instruction, 20 % of its period.
  - name: fw.mcu.ram
    group: firmware
    kind: size
    unit: B
    budget: 98304
    measure: {from: mcu, line: fw.mcu.ram}
    comment: 96 KiB of the 128 KiB SRAM of the target (STM32F4 class), the rest for a CAN driver and DMA
  - name: fw.mcu.flash
    group: firmware
    kind: size
    unit: B
    budget: 131072
    measure: {from: mcu, line: fw.mcu.flash}
    comment: 128 KiB, an eighth of a 1 MiB STM32F4 flash, so a bootloader and two image slots fit

  # ---------------------------------------------------------------- server
  - name: server.plan_local
    group: server
    kind: host_timing
    stat: median
    unit: ms
    budget: 50
    measure: {from: sim, path: plan_local_ms.median}
    comment: >
      The paper's local plan runtime is 16-64 ms per call (Table: 28.7-45.8 ms for MUI-TARE); with
      replanning at 1 Hz for every agent of a sub-map, 50 ms keeps 3 agents under 15 % of the second.
  - name: server.plan_local.p99
    group: server
    kind: host_timing
    stat: p99
    unit: ms
    budget: 150
    measure: {from: sim, path: plan_local_ms.p99}
    comment: 3 x the median budget; the 1 Hz replanning cycle must still fit with 3 agents
  - name: server.plan_global
    group: server
    kind: host_timing
    stat: median
    unit: ms
    budget: 25
    measure: {from: sim, path: plan_global_ms.median}
    comment: the paper's global plan runtime is 8-23 ms per call (23.19 ms for MUI-TARE, 3 agents, garage)
  - name: server.plan_global.p99
    group: server
    kind: host_timing
    stat: p99
    unit: ms
    budget: 100
    measure: {from: sim, path: plan_global_ms.p99}
    comment: 4 x the median budget, a tenth of the 1 s replanning period
  - name: server.merge_per_keyframe
    group: server
    kind: host_timing
    stat: median
    unit: ms
    budget: 10
    measure: {from: sim, path: extra.merge_ms.median}
    comment: >
      Merge engine work per keyframe (descriptor, retrieval, sequence matching). 3 agents at up to
      10 keyframes/s each send 30 keyframes/s: 10 ms each is 30 % of the server's second.
  - name: server.merge_per_keyframe.p99
    group: server
    kind: host_timing
    stat: p99
    unit: ms
    budget: 100
    measure: {from: sim, path: extra.merge_ms.p99}
    comment: a slow keyframe (one with ICP candidates) may take a tenth of a second
  - name: server.icp_pair
    group: server
    kind: host_timing
    stat: median
    unit: ms
    budget: 100
    measure: {from: bench, program: bench-merge, line: merge.icp_ms_5k}
    comment: >
      Point-to-plane ICP of two 5,000-point scans (target k-d tree and normals included). A candidate
      merge registers a few pairs within the 1 s merge update; 100 ms each leaves most of it.
  - name: server.icp_pair.p99
    group: server
    kind: host_timing
    stat: p99
    unit: ms
    budget: 250
    measure: {from: bench, program: bench-merge, line: merge.icp_ms_5k}
    comment: a quarter of the 1 s merge update

  # ---------------------------------------------------------------- bus (CAN FD 1/5 Mbit/s)
  # The model: every agent streams keyframes at its full 40 kB/s token-bucket budget, plus pose (10 Hz),
  # heartbeat and ack (2 Hz), a full 128-waypoint path and its ack (1 Hz); worst-case bit stuffing.
  # 50 % is the usual ceiling for sustained CAN load, so that high-priority frames (emergency stop,
  # velocity commands) keep their latency and retransmissions after errors have room.
  - name: bus.model.fd.n1
    group: bus
    kind: model
    unit: "%"
    budget: 50
    measure: {from: model, program: bench-budget, line: budget.bus_model.fd.n1, args: [--bandwidth, "40000"]}
    comment: one agent at its full keyframe budget; 50 % is the sustained-load ceiling
  - name: bus.model.fd.n2
    group: bus
    kind: model
    unit: "%"
    budget: 50
    measure: {from: model, program: bench-budget, line: budget.bus_model.fd.n2, args: [--bandwidth, "40000"]}
    comment: two agents (the paper's N=2)
  - name: bus.model.fd.n3
    group: bus
    kind: model
    unit: "%"
    budget: 50
    measure: {from: model, program: bench-budget, line: budget.bus_model.fd.n3, args: [--bandwidth, "40000"]}
    comment: three agents (the paper's N=3, make run)
  - name: bus.model.fd.n4
    group: bus
    kind: model
    unit: "%"
    budget: 50
    measure: {from: model, program: bench-budget, line: budget.bus_model.fd.n4, args: [--bandwidth, "30000"]}
    comment: >
      Four agents fit only with the keyframe budget lowered to 30 kB/s each (muitare-sim run
      --bandwidth 30000): at 40 kB/s the model gives 54 %, over the ceiling.
  - name: bus.model.classic.n2
    group: bus
    kind: model
    unit: "%"
    budget: 50
    measure: {from: model, program: bench-budget, line: budget.bus_model.classic.n2, args: [--bandwidth, "8000"]}
    comment: >
      Classic CAN (1 Mbit/s, 8-byte frames, --can classic) carries two agents only at 8 kB/s each (the
      rate the garage run really used, 4.7-8.8 kB/s); one agent at 40 kB/s would need 97 % of it.
  - name: bus.sim.n3
    group: bus
    kind: sim
    unit: "%"
    budget: 50
    measure: {from: sim, path: bus_load_pct}
    comment: the load the short run really put on the in-process bus (3 agents, CAN FD); deterministic for its seed
