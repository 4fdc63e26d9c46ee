"""Bake benchmark (issue 6): LifeFish against the usual ways of keying.

Run with a bpy wheel environment (not a test):

    .venvs/bpy-5.0.1/bin/python benchmarks/bench_bake.py

It prints, from one run on one machine: the LifeFish full bake (simulate
and write keys) of N = 1, 10, 100 rigged fish over T = 2,400 frames; the
same keys written with one ``keyframe_insert`` per channel per frame (timed
on a subset of fish and scaled, as printed); ``bpy.ops.nla.bake`` re-baking
objects that already carry the same animated channels; the floor (the same
precomputed arrays written with bulk ``foreach_set``); the simulation alone
for 1,000 fish; and the peak memory of the 100-fish bake. Then the ratios and
how the cost grows with N and T. ``--quick`` uses 240 frames (a smoke run).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import bpy
import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from lifefish_addon.blender import bake, keyframes  # noqa: E402
from lifefish_addon.core.parameters import FishParameters  # noqa: E402
from lifefish_addon.core.simulation import DEFAULT_TIME_STEP_S, simulate  # noqa: E402
from lifefish_addon.core.tank import Tank  # noqa: E402

FPS = 24
TANK = Tank(center_m=(0.0, 0.0, 0.5), size_m=(3.0, 1.5, 1.0))
FIN_BONE = "caudal_fin"
BASELINE_FISH = 2
"""Fish timed with keyframe_insert when N is larger (scaled by N / this)."""
REPEATS = 3
"""LifeFish and floor runs per N; the best is reported."""
GROWTH_FISH = 10
"""Fish in the runs that measure growth with T (the full length is the N = 10 row)."""


# --- scene -----------------------------------------------------------------------

def build_school(count: int, seed: int = 0) -> list:
    """A fresh scene with ``count`` armature fish sharing one rig (a fin bone)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = FPS
    data = bpy.data.armatures.new("Fish rig")
    template = bpy.data.objects.new("template", data)
    scene.collection.objects.link(template)
    bpy.context.view_layer.objects.active = template
    bpy.ops.object.mode_set(mode='EDIT')
    bone = data.edit_bones.new(FIN_BONE)
    bone.head, bone.tail = (0.0, 0.02, 0.0), (0.0, 0.05, 0.0)
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.data.objects.remove(template)
    rng = np.random.default_rng(seed)
    low = TANK.minimum_m + 0.2
    high = TANK.maximum_m - 0.2
    fish = []
    for index in range(count):
        obj = bpy.data.objects.new(f"Fish.{index:04d}", data)
        scene.collection.objects.link(obj)
        obj.location = rng.uniform(low, high)
        obj.rotation_mode = 'XYZ'
        obj.rotation_euler = (0.0, 0.0, rng.uniform(-math.pi, math.pi))
        fish.append(obj)
    bpy.context.view_layer.update()
    return fish


def job_for(fish: list, frames: int) -> bake.BakeJob:
    specs = [bake.FishBakeSpec(obj=obj, parameters=FishParameters(), seed=index,
                               armature=obj, fin_bone=FIN_BONE)
             for index, obj in enumerate(fish)]
    return bake.BakeJob(fish=specs, tank=TANK, food_positions_m=np.zeros((0, 3)),
                        frame_start=1, frame_end=frames, fps=float(FPS))


def channel_arrays(job: bake.BakeJob, trajectory) -> list[list[tuple[str, int, str, np.ndarray]]]:
    """Per fish, the (data path, index, group, values) LifeFish keys, precomputed."""
    plans = bake._plan_job(job)
    fin_path = f'pose.bones["{FIN_BONE}"].rotation_quaternion'
    result = []
    for index, plan in enumerate(plans):
        location, rotation = bake._object_channels(plans, trajectory, range(index, index + 1))[0]
        fin = bake._fin_channels('QUATERNION', plan.fin_axis, trajectory.fin_angle[index])
        group = bake.TRANSFORM_GROUP
        result.append([("location", i, group, location[:, i]) for i in range(3)]
                      + [("rotation_euler", i, group, rotation[:, i]) for i in range(3)]
                      + [(fin_path, i, FIN_BONE, fin[:, i]) for i in range(4)])
    return result


# --- the measurements ----------------------------------------------------------------

def measure_lifefish(count: int, frames: int) -> dict:
    fish = build_school(count)
    job = job_for(fish, frames)
    begin = time.perf_counter()
    result = bake.bake(job, progress=lambda fraction, message: None)
    total = time.perf_counter() - begin
    return {"seconds": total, "simulation": result.simulation_seconds,
            "write": result.write_seconds, "keys": result.keys_written,
            "trajectory": result.trajectory}


def best_times(runs: list[dict]) -> dict:
    """The best (smallest) total, simulation and write seconds of runs."""
    return {name: min(run[name] for run in runs)
            for name in ("seconds", "simulation", "write")}


def measure_floor(count: int, frames: int, trajectory) -> dict:
    """Bulk writing of the precomputed arrays: the same actions, F-curves
    (in the same groups) and keys, assigned; nothing computed."""
    fish = build_school(count)
    arrays = channel_arrays(job_for(fish, frames), trajectory)
    frame_numbers = np.arange(1, frames + 1, dtype=np.float32)
    keys = 0
    begin = time.perf_counter()
    for obj, channels in zip(fish, arrays):
        action = keyframes.new_action(obj, obj.name + "_floor")
        for path, index, group, values in channels:
            keys += keyframes.write_fcurve(
                keyframes.fcurve_for(action, obj, path, index, group), frame_numbers, values)
        keyframes.assign_action(obj, action, keyframes.own_slot(action))
    return {"seconds": time.perf_counter() - begin, "keys": keys}


def measure_baseline(count: int, frames: int, trajectory) -> dict:
    """One keyframe_insert per channel per frame, on a subset of the fish."""
    timed = min(count, BASELINE_FISH)
    fish = build_school(timed)
    arrays = channel_arrays(job_for(fish, frames), trajectory)
    bones = [obj.pose.bones[FIN_BONE] for obj in fish]
    keys = 0
    begin = time.perf_counter()
    for k in range(frames):
        frame = k + 1
        for obj, bone, channels in zip(fish, bones, arrays):
            obj.location = [channels[i][3][k] for i in range(3)]
            obj.rotation_euler = [channels[3 + i][3][k] for i in range(3)]
            bone.rotation_quaternion = [channels[6 + i][3][k] for i in range(4)]
            for i in range(3):
                obj.keyframe_insert("location", index=i, frame=frame)
            for i in range(3):
                obj.keyframe_insert("rotation_euler", index=i, frame=frame)
            for i in range(4):
                bone.keyframe_insert("rotation_quaternion", index=i, frame=frame)
            keys += 10
    seconds = time.perf_counter() - begin
    return {"seconds": seconds * count / timed, "timed_seconds": seconds,
            "timed_fish": timed, "keys": keys * count // timed}


def measure_nla_bake(count: int, frames: int, trajectory) -> dict:
    """nla.bake of fish whose actions already carry the same channels."""
    fish = build_school(count)
    arrays = channel_arrays(job_for(fish, frames), trajectory)
    frame_numbers = np.arange(1, frames + 1, dtype=np.float64)
    for obj, channels in zip(fish, arrays):
        action = keyframes.new_action_for(obj, obj.name + "_source")
        for path, index, group, values in channels:
            keyframes.write_fcurve(keyframes.fcurve_for(action, obj, path, index, group),
                                   frame_numbers, values)
    for obj in fish:
        obj.select_set(True)
    bpy.context.view_layer.objects.active = fish[0]
    begin = time.perf_counter()
    bpy.ops.nla.bake(frame_start=1, frame_end=frames, only_selected=False,
                     visual_keying=False, use_current_action=False,
                     bake_types={'POSE', 'OBJECT'}, channel_types={'LOCATION', 'ROTATION'})
    seconds = time.perf_counter() - begin
    keys = sum(len(fc.keyframe_points) for obj in fish
               for fc in keyframes.fcurves_of(obj.animation_data.action, obj))
    return {"seconds": seconds, "keys": keys}


def measure_simulation(count: int, frames: int) -> dict:
    rng = np.random.default_rng(1)
    begin = time.perf_counter()
    simulate([FishParameters()] * count, list(range(count)), TANK, (frames - 1) / FPS, FPS,
             initial_position_m=rng.uniform(TANK.minimum_m + 0.2, TANK.maximum_m - 0.2,
                                            size=(count, 3)))
    seconds = time.perf_counter() - begin
    steps = round((frames - 1) / FPS / DEFAULT_TIME_STEP_S)
    return {"seconds": seconds, "fish_steps_per_s": count * steps / seconds}


def peak_rss_mib() -> tuple[float, str]:
    """This process's peak resident set size and where it was read.

    Linux's VmHWM belongs to the process image; getrusage's ru_maxrss
    survives exec, so in a child it can report the parent's peak.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024, "/proc/self/status VmHWM"
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "getrusage ru_maxrss"


def memory_child(count: int, frames: int) -> None:
    """In a fresh process: peak RSS and traced Python/numpy peak of one bake."""
    fish = build_school(count)
    job = job_for(fish, frames)
    before, _ = peak_rss_mib()
    tracemalloc.start()
    bake.bake(job, progress=lambda fraction, message: None)
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    after, source = peak_rss_mib()
    print(json.dumps({"rss_before_mib": before, "rss_peak_mib": after, "source": source,
                      "traced_peak_mib": traced_peak / 2 ** 20}))


def measure_memory(count: int, frames: int) -> dict:
    output = subprocess.run(
        [sys.executable, __file__, "--memory-child", str(count), "--frames", str(frames)],
        check=True, capture_output=True, text=True, cwd=REPO_ROOT).stdout
    return json.loads(output.strip().splitlines()[-1])


# --- report ----------------------------------------------------------------------------

def slope(sizes, seconds) -> float:
    """Exponent b of seconds ~ size^b (least squares in log-log)."""
    return float(np.polyfit(np.log(sizes), np.log(seconds), 1)[0])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=2400)
    parser.add_argument("--quick", action="store_true", help="240 frames, a smoke run")
    parser.add_argument("--memory-child", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    frames = 240 if args.quick else args.frames
    if args.memory_child:
        memory_child(args.memory_child, frames)
        return 0

    print(f"LifeFish bake benchmark, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.system()} "
          f"{platform.release()}; Python {platform.python_version()}; "
          f"Blender {bpy.app.version_string}; numpy {np.__version__}")
    print(f"T = {frames} frames at {FPS} fps; each fish an armature: location, Euler "
          f"rotation and a caudal-fin bone quaternion (10 channels)\n")

    rows = []
    lifefish = {}
    growth_t = {}
    for count in (1, 10, 100):
        # Best of REPEATS for the bulk writers: the first run in a process
        # also pays for growing the heap to hold the keys.
        runs = [measure_lifefish(count, frames) for _ in range(REPEATS)]
        if count == GROWTH_FISH:
            growth_t[frames] = best_times(runs)
        lifefish[count] = min(runs, key=lambda run: run["seconds"])
        lifefish[count]["write"] = min(run["write"] for run in runs)
        trajectory = lifefish[count].pop("trajectory")
        floor = min((measure_floor(count, frames, trajectory) for _ in range(REPEATS)),
                    key=lambda run: run["seconds"])
        baseline = measure_baseline(count, frames, trajectory)
        nla = measure_nla_bake(count, frames, trajectory)
        rows.append((count, lifefish[count], floor, baseline, nla))

    header = (f"{'N':>4} {'keys':>10} | {'LifeFish':>9} {'(sim':>7} {'write)':>7} | "
              f"{'floor':>7} | {'keyframe_insert':>15} | {'nla.bake':>9} {'keys':>9} | "
              f"{'base/LF':>8} {'nla/LF':>7} {'write/floor':>11}")
    print(header)
    print("-" * len(header))
    for count, ours, floor, baseline, nla in rows:
        scaled = "" if baseline["timed_fish"] == count else "*"
        print(f"{count:>4} {ours['keys']:>10,} | {ours['seconds']:>8.3f}s "
              f"{ours['simulation']:>6.3f}s {ours['write']:>6.3f}s | "
              f"{floor['seconds']:>6.3f}s | {baseline['seconds']:>13.2f}s{scaled:1} | "
              f"{nla['seconds']:>8.2f}s {nla['keys']:>9,} | "
              f"{baseline['seconds'] / ours['seconds']:>7.1f}x "
              f"{nla['seconds'] / ours['seconds']:>6.1f}x "
              f"{ours['write'] / floor['seconds']:>10.2f}x")
    print(f"* keyframe_insert timed on {BASELINE_FISH} fish over all {frames} frames "
          f"({rows[-1][3]['timed_seconds']:.2f} s for N = 100) and scaled by N / "
          f"{BASELINE_FISH}; linear in the fish (one action each): 1 fish took "
          f"{rows[0][3]['timed_seconds']:.2f} s.")
    print("  The baseline and the floor exclude the simulation; LifeFish includes it.")
    print(f"  LifeFish and floor: best of {REPEATS} runs (LifeFish write: its best write "
          f"time); keyframe_insert and nla.bake: one run.")
    print("  nla.bake also keys the fin bone's location (13 channels a fish, see its "
          "key count).\n")

    for length in (frames // 4, frames // 2):
        growth_t[length] = best_times(
            [measure_lifefish(GROWTH_FISH, length) for _ in range(REPEATS)])
    growth_t = dict(sorted(growth_t.items()))
    big = measure_simulation(1000, frames)
    memory = measure_memory(100, frames)

    counts = (1, 10, 100)
    lengths = tuple(growth_t)
    print(f"simulation alone, N = 1000, T = {frames}: {big['seconds']:.2f} s "
          f"({big['fish_steps_per_s']:,.0f} fish-steps/s at the "
          f"1/{1 / DEFAULT_TIME_STEP_S:.0f} s step)")
    print(f"memory, N = 100 bake in a fresh process: peak RSS {memory['rss_peak_mib']:.0f} MiB "
          f"({memory['source']}; peak {memory['rss_before_mib']:.0f} MiB with Blender and "
          f"the scene loaded, before the bake); tracemalloc peak of Python/numpy "
          f"allocations during the bake {memory['traced_peak_mib']:.1f} MiB")
    print("growth (seconds ~ size^b):")
    print(f"  with N (T = {frames}): full bake b = "
          f"{slope(counts, [lifefish[n]['seconds'] for n in counts]):.2f}, simulation "
          f"b = {slope(counts, [lifefish[n]['simulation'] for n in counts]):.2f}, key writing "
          f"b = {slope(counts, [lifefish[n]['write'] for n in counts]):.2f}")
    print(f"  with T (N = {GROWTH_FISH}, T = {', '.join(map(str, lengths))}; best of {REPEATS}): "
          f"full bake b = "
          f"{slope(lengths, [growth_t[t]['seconds'] for t in lengths]):.2f} "
          f"({', '.join(format(growth_t[t]['seconds'], '.3f') for t in lengths)} s), key writing "
          f"b = {slope(lengths, [growth_t[t]['write'] for t in lengths]):.2f}")
    per_key_us = 1e6 * lifefish[100]["write"] / lifefish[100]["keys"]
    print(f"  key writing at N = 100: {per_key_us:.3f} us a key\n")

    ours, floor, baseline, nla = rows[-1][1:]
    targets = [
        ("full bake >= 50x faster than keyframe_insert (N = 100)",
         baseline["seconds"] / ours["seconds"], 50.0, True),
        ("full bake faster than nla.bake (N = 100)", nla["seconds"] / ours["seconds"], 1.0,
         True),
        ("key writing within 1.5x the floor (N = 100)", ours["write"] / floor["seconds"], 1.5,
         False),
    ]
    for label, value, limit, higher_is_better in targets:
        met = value >= limit if higher_is_better else value <= limit
        print(f"target {label}: {value:.2f}x -> {'met' if met else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
