"""Run every benchmark under bench/ in turn (``make bench``)."""
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

for script in ("bench_drive.py", "bench_handler.py", "bench_pose.py", "bench_neutral.py", "bench_scan_match.py",
               "bench_landmarks.py", "bench_markup.py", "bench_tracking.py", "bench_turn.py"):
    print(f"\n## {script}\n", flush=True)
    code = subprocess.call([sys.executable, str(HERE / script)], cwd=HERE.parent)
    if code:
        sys.exit(code)
