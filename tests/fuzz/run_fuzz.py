#!/usr/bin/env python3
"""Builds and runs the libFuzzer targets for ctest (label `fuzz`).

usage: run_fuzz.py build SOURCE_DIR FUZZ_BUILD_DIR CC CXX
       run_fuzz.py run TARGET SOURCE_DIR FUZZ_BUILD_DIR SECONDS

build: configures tests/fuzz/project with clang-14 into FUZZ_BUILD_DIR and builds the three
       targets and the corpus tool.
run:   TARGET is scenario, mcap or cdr.
       1. replays every file in tests/fuzz/regressions/TARGET/ (crashes found before; each
          must now pass),
       2. builds the seed corpus: scenario = every YAML file of deploy/scenarios and
          tests/scenarios (bad files included); mcap and cdr = what armada_fuzz_corpus makes
          of tests/fuzz/corpus/run-tiny.mcap (a recorded run),
       3. fuzzes for SECONDS seconds (libFuzzer -max_total_time) from the seeds plus the
          corpus grown by earlier runs in this build tree.
       A finding fails the test; the input is left in FUZZ_BUILD_DIR/artifacts/TARGET/ and
       the message says how to keep it as a regression file.
"""
import glob
import os
import shutil
import subprocess
import sys
import time


def sh(cmd, **kw):
    print("+ " + " ".join(cmd), flush=True)
    return subprocess.run(cmd, **kw)


def build(src, bdir, cc, cxx):
    for tool in (cc, cxx):
        if not shutil.which(tool):
            print(f"fuzz: {tool} not found: run deploy/install-test-deps.sh (clang-14, libfuzzer-14-dev, libclang-rt-14-dev)")
            return 1
    t0 = time.time()
    r = sh(["cmake", "-S", os.path.join(src, "tests/fuzz/project"), "-B", bdir, f"-DCMAKE_C_COMPILER={cc}",
            f"-DCMAKE_CXX_COMPILER={cxx}", "-DCMAKE_BUILD_TYPE=None"])
    if r.returncode == 0:
        r = sh(["cmake", "--build", bdir, "-j2", "--target", "scenario_fuzz", "mcap_fuzz", "cdr_fuzz", "armada_fuzz_corpus"])
    print(f"fuzz: build {'ok' if r.returncode == 0 else 'FAILED'} in {time.time() - t0:.0f} s", flush=True)
    return r.returncode


def run(target, src, bdir, seconds):
    fuzzer = os.path.join(bdir, f"{target}_fuzz")
    if not os.path.exists(fuzzer):
        print(f"fuzz: {fuzzer} missing (the fuzz.build test builds it)")
        return 1
    work = os.path.join(bdir, "work", target)
    seeds = os.path.join(work, "seeds")
    grown = os.path.join(bdir, "corpus", target)  # kept between runs of this build tree
    artifacts = os.path.join(bdir, "artifacts", target) + "/"
    shutil.rmtree(work, ignore_errors=True)
    for d in (seeds, grown, artifacts):
        os.makedirs(d, exist_ok=True)

    # 1. Regressions: every file once, exactly.
    regressions = sorted(glob.glob(os.path.join(src, "tests/fuzz/regressions", target, "*")))
    regressions = [f for f in regressions if os.path.isfile(f) and not f.endswith(".md")]
    if regressions:
        r = sh([fuzzer, "-rss_limit_mb=2048", "-timeout=30", *regressions], capture_output=True, text=True)
        if r.returncode != 0:
            print(r.stdout[-4000:] + r.stderr[-8000:])
            print(f"fuzz: {target}: a regression file fails again")
            return 1
    print(f"fuzz: {target}: {len(regressions)} regression files pass", flush=True)

    # 2. Seeds.
    if target == "scenario":
        files = glob.glob(os.path.join(src, "deploy/scenarios/*.yaml")) + glob.glob(os.path.join(src, "tests/scenarios/**/*.yaml"), recursive=True)
        for f in files:
            shutil.copy(f, os.path.join(seeds, os.path.basename(os.path.dirname(f)) + "-" + os.path.basename(f)))
    else:
        mdir, cdir = os.path.join(work, "mcap"), os.path.join(work, "cdr")
        r = sh([os.path.join(bdir, "armada_fuzz_corpus"), "seeds", os.path.join(src, "tests/fuzz/corpus/run-tiny.mcap"), mdir, cdir])
        if r.returncode != 0:
            return 1
        for f in glob.glob(os.path.join(mdir if target == "mcap" else cdir, "*")):
            shutil.copy(f, seeds)
    print(f"fuzz: {target}: {len(os.listdir(seeds))} seeds, {len(os.listdir(grown))} inputs grown by earlier runs", flush=True)

    # 3. Fuzz for the budget. -max_len: scenarios up to 24 KiB (the largest seed is 19 KiB),
    # recordings up to 32 KiB, samples up to 4 KiB.
    max_len = {"scenario": 24576, "mcap": 32768, "cdr": 4096}[target]
    t0 = time.time()
    r = sh([fuzzer, f"-max_total_time={seconds}", f"-max_len={max_len}", "-timeout=10", "-rss_limit_mb=2048",
            "-print_final_stats=1", f"-artifact_prefix={artifacts}", grown, seeds], capture_output=True, text=True)
    took = time.time() - t0
    stats = [line for line in r.stderr.splitlines() if line.startswith("stat::") or line.startswith("Done ")]
    print("\n".join(stats))
    found = sorted(os.listdir(artifacts))
    if r.returncode != 0 or found:
        print(r.stderr[-8000:])
        print(f"fuzz: {target}: FINDING after {took:.0f} s: {', '.join(found) or '(no artifact)'} in {artifacts}\n"
              f"  reproduce: {fuzzer} {artifacts}<file>\n"
              f"  keep it:   cp {artifacts}<file> {os.path.join(src, 'tests/fuzz/regressions', target)}/<what-it-is> (and fix it)")
        return 1
    if took < seconds - 1:
        print(f"fuzz: {target}: stopped after {took:.0f} s, before its budget of {seconds} s")
        return 1
    print(f"fuzz: {target}: {seconds} s of fuzzing, no finding", flush=True)
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 6 and sys.argv[1] == "build":
        sys.exit(build(*sys.argv[2:6]))
    if len(sys.argv) == 6 and sys.argv[1] == "run":
        sys.exit(run(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5])))
    print(__doc__)
    sys.exit(2)
