"""Runs every benchmark module in bench/ (each writes bench/results/<name>.json and prints a table).

Each benchmark runs in its own interpreter: several of them start a ROS node, and rospy allows
one init_node per process; a crash of one must not take the others' figures with it.

Usage: scripts/with-env.sh python bench/run_all.py [name ...]
"""
import pathlib
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
SKIP = {"benchlib", "run_all"}
TIMEOUT = 3600  # s per benchmark


def main(argv):
    names = argv or sorted(p.stem for p in HERE.glob("*.py") if p.stem not in SKIP and not p.stem.startswith("_"))
    failed = []
    for name in names:
        script = HERE / f"{name}.py"
        if not script.is_file():
            print(f"no benchmark {name!r} (known: {', '.join(sorted(p.stem for p in HERE.glob('*.py')))})")
            failed.append(name)
            continue
        try:
            code = subprocess.run([sys.executable, str(script)], cwd=HERE.parent, timeout=TIMEOUT).returncode
        except subprocess.TimeoutExpired:
            print(f"benchmark {name} did not finish within {TIMEOUT} s")
            code = -1
        if code != 0:
            failed.append(name)
    if failed:
        print(f"\nbenchmarks failed: {', '.join(failed)}")
        return 1
    print(f"\nbenchmarks done: {', '.join(names)} (results in bench/results/)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
