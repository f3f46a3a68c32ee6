"""Runs every benchmark module in bench/ (each writes bench/results/<name>.json and prints a table).

Usage: scripts/with-env.sh python bench/run_all.py [name ...]
"""
import importlib
import pathlib
import sys
import traceback

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
SKIP = {"benchlib", "run_all"}


def main(argv):
    names = argv or sorted(p.stem for p in HERE.glob("*.py") if p.stem not in SKIP and not p.stem.startswith("_"))
    failed = []
    for name in names:
        try:
            importlib.import_module(name).main()
        except Exception:  # one broken benchmark must not hide the others' figures
            traceback.print_exc()
            failed.append(name)
    if failed:
        print(f"\nbenchmarks failed: {', '.join(failed)}")
        return 1
    print(f"\nbenchmarks done: {', '.join(names)} (results in bench/results/)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
