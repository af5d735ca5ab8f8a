"""A tiny real training run on a mini dataset made by pace-datagen: the loss must fall.

Run by CTest with PACE_DATAGEN (the pace-datagen binary) and PACE_TEST_WORK (a scratch directory) set.
Expected behaviour, derived: on a fixed batch of a few samples an Adam step at lr 1e-3 lowers the loss of
that batch; over 40 steps on 24 records the mean loss of the last 10 steps must be below that of the first
10 (in practice by 20-40%: the map cross-entropy alone starts near ln 3 = 1.1 per cell).
"""
import csv
import json
import os
import subprocess
import sys
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "models"))

from pace_models import export, train  # noqa: E402


class TinyTrainingTest(unittest.TestCase):
    def test_loss_falls_and_checkpoint_resumes_and_exports(self):
        work = os.environ["PACE_TEST_WORK"]
        data = os.path.join(work, "data")
        if not os.path.exists(os.path.join(data, "manifest.json")):
            subprocess.run([os.environ["PACE_DATAGEN"], "--worlds", "10", "--seed", "3", "--out", data,
                            "--samples-per-world", "2", "--threads", "2", "--quiet"], check=True)
        run = os.path.join(work, "run")
        log = os.path.join(work, "steps.csv")
        for p in (log, os.path.join(run, "checkpoint.pt")):
            if os.path.exists(p):
                os.remove(p)
        common = ["--data", data, "--out", run, "--batch-size", "2", "--lr", "1e-3", "--threads", "2",
                  "--val-samples", "4", "--log-every", "10", "--step-log", log, "--epochs", "100",
                  "--checkpoint-every", "20"]
        self.assertEqual(train.main(common + ["--max-steps", "20"]), 0)
        # Second invocation resumes from the step-20 checkpoint and goes on to 40.
        self.assertEqual(train.main(common + ["--max-steps", "40"]), 0)
        with open(log) as f:
            rows = [(int(s), float(v)) for s, v in csv.reader(f)]
        steps = [s for s, _ in rows]
        self.assertEqual(steps, list(range(1, 41)), "resume must continue at step 21, not restart")
        losses = [v for _, v in rows]
        first, last = sum(losses[:10]) / 10, sum(losses[-10:]) / 10
        self.assertLess(last, first, f"loss did not fall: first 10 steps {first:.3f}, last 10 {last:.3f}")
        meta = export.export(os.path.join(run, "last.pt"), os.path.join(work, "export"), version="tiny", data_dir=data)
        self.assertEqual(meta["model_version"], "compact/tiny")
        for name in ("weights.pt", "forecaster.ts", "forecaster_bf16.ts", "model.json"):
            self.assertTrue(os.path.exists(os.path.join(work, "export", name)), name)
        # model.json must be strict JSON (the C++ runtime refuses NaN / Infinity): a run stopped before its
        # first validation has best_val = inf, which must be written as null.
        with open(os.path.join(work, "export", "model.json")) as f:
            json.loads(f.read(), parse_constant=lambda c: self.fail(f"model.json contains {c}"))


if __name__ == "__main__":
    unittest.main()
