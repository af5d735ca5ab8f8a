"""Forecaster v2 tooling end to end on a mini dataset made by pace-datagen: every subgoal loss trains with
mirroring, learning curves are written every --eval-every steps and continue across a resume without
repeating a step, the plot is drawn, and a spatial-ce run exports a spatial-softmax heatmap that the
evaluation decodes both ways.

Run by CTest with PACE_DATAGEN (the pace-datagen binary) and PACE_TEST_WORK (a scratch directory) set.
Expected rows, derived: --eval-every 2 with --max-steps 3 evaluates at steps 0, 2 and 3 (the last step);
the resumed run to --max-steps 6 adds 4 and 6. A row for step 5 planted in curves.csv before the resume
stands for an evaluation written after the step-3 checkpoint by a run that then died: it must be dropped.
"""
import csv
import json
import os
import subprocess
import sys
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "models"))

from pace_models import eval_forecast, export, plot_curves, recalibrate_bn, subgoal, train  # noqa: E402


def curve_rows(run):
    with open(os.path.join(run, "curves.csv"), newline="") as f:
        return list(csv.DictReader(f))


class TrainingV2Test(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = os.environ["PACE_TEST_WORK"]
        cls.data = os.path.join(cls.work, "data")
        if not os.path.exists(os.path.join(cls.data, "manifest.json")):
            subprocess.run([os.environ["PACE_DATAGEN"], "--worlds", "6", "--seed", "5", "--out", cls.data,
                            "--samples-per-world", "2", "--threads", "2", "--quiet"], check=True)

    # The focal run also trains with the map loss's weights off their defaults.
    WEIGHTED = ["--class-weights", "1,2,10", "--known-cell-weight", "0.5"]

    def common(self, run, loss):
        return ["--data", self.data, "--out", run, "--batch-size", "2", "--lr", "1e-3", "--threads", "2",
                "--val-samples", "2", "--log-every", "2", "--epochs", "100", "--checkpoint-every", "100",
                "--mirror", "0.5", "--eval-every", "2", "--subgoal-loss", loss] + \
            (self.WEIGHTED if loss == "focal" else [])

    def fresh_run(self, name):
        run = os.path.join(self.work, name)
        for f in ("checkpoint.pt", "curves.csv", "metrics.csv"):
            if os.path.exists(os.path.join(run, f)):
                os.remove(os.path.join(run, f))
        return run

    def test_losses_curves_resume_plot_export(self):
        runs = {}
        for loss in subgoal.LOSSES:
            with self.subTest(loss):
                run = self.fresh_run("run-" + loss)
                runs[loss] = run
                self.assertEqual(train.main(self.common(run, loss) + ["--max-steps", "3"]), 0)
                rows = curve_rows(run)
                self.assertEqual([int(r["step"]) for r in rows], [0, 2, 3])
                for r in rows:
                    for k in train.CURVE_FIELDS:
                        self.assertNotEqual(r[k], "", k)
                        float(r[k])
                with open(os.path.join(run, "run.json")) as f:
                    args = json.load(f)["args"]
                self.assertEqual(args["subgoal_weight"], subgoal.DEFAULT_WEIGHTS[loss])
                self.assertEqual(args["class_weights"], [1.0, 2.0, 10.0] if loss == "focal" else [1.0, 2.0, 5.0])

        # Resume: a stale row past the checkpoint is dropped, and no step appears twice.
        run = runs["focal"]
        with open(os.path.join(run, "curves.csv"), "a") as f:
            f.write("5" + ",0" * (len(curve_rows(run)[0]) - 1) + "\n")
        self.assertEqual(train.main(self.common(run, "focal") + ["--max-steps", "6"]), 0)
        self.assertEqual([int(r["step"]) for r in curve_rows(run)], [0, 2, 3, 4, 6])
        # Resuming with another subgoal loss (or mirror probability, or map loss weights) is refused.
        with self.assertRaises(SystemExit):
            train.main(self.common(run, "mse") + ["--max-steps", "8"])
        for other in (["--class-weights", "1,2,5"], ["--known-cell-weight", "1"]):
            with self.subTest(other), self.assertRaises(SystemExit):
                train.main(self.common(run, "focal") + other + ["--max-steps", "8"])
        # A learning-rate decay that would have begun before step 6 (8 - 4 = 4) is refused.
        with self.assertRaises(SystemExit):
            train.main(self.common(run, "focal") + ["--max-steps", "8", "--lr-decay-steps", "4"])

        png_path = os.path.join(self.work, "curves.png")
        self.assertEqual(plot_curves.main(list(runs.values()) + ["--out", png_path]), 0)
        with open(png_path, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")

        out = os.path.join(self.work, "export-spatial-ce")
        meta = export.export(os.path.join(runs["spatial-ce"], "last.pt"), out, version="tiny", data_dir=self.data)
        self.assertEqual(meta["subgoal"], {"loss": "spatial-ce", "heatmap": "spatial-softmax", "decoding": "argmax"})
        for decode in subgoal.DECODINGS:
            ev = os.path.join(self.work, "eval-" + decode)
            self.assertEqual(eval_forecast.main(["--model", out, "--data", self.data, "--out", ev, "--max-samples",
                                                 "2", "--gallery", "0", "--threads", "2", "--decode", decode]), 0)
            with open(os.path.join(ev, "metrics.json")) as f:
                m = json.load(f)
            self.assertEqual(m["decode"], decode)
            self.assertEqual([r["row"] for r in m["rows"]][-1], "model")

    def test_learning_rate_schedule_by_hand(self):
        """lr_at over 10 steps with a decay of 4: steps 0..6 at the base rate, then (10 - s) / 4 of it:
        0.75, 0.5, 0.25 for steps 7, 8, 9. decay_conflict: a run at step 6 may take a decay that starts at
        step 8 (12 - 4) or not at all, not one that started at step 4 (10 - 6), nor drop one that began."""
        self.assertEqual([train.lr_at(s, 10, 2.0, 4) for s in range(10)],
                         [2.0] * 7 + [1.5, 1.0, 0.5])
        self.assertEqual(train.lr_at(9, 10, 2.0, 0), 2.0)
        # "P%" is that share of the run's steps, rounded down: 20% of 10 is 2, 25% of 10 is 2.
        self.assertEqual([train.resolve_decay_steps(s, 10) for s in ("4", 4, "20%", "25%", "0")], [4, 4, 2, 2, 0])
        for bad in ("-1", "x", "120%"):
            with self.assertRaises(ValueError):
                train.resolve_decay_steps(bad, 10)
        self.assertIsNone(train.decay_conflict(6, (10, 0), (12, 4)))
        self.assertIsNone(train.decay_conflict(6, (10, 0), (20, 0)))
        self.assertIsNone(train.decay_conflict(6, (10, 4), (10, 4)))
        self.assertIn("differ on steps already done", train.decay_conflict(6, (10, 0), (10, 6)))
        self.assertIsNotNone(train.decay_conflict(6, (10, 6), (10, 0)))
        self.assertIsNotNone(train.decay_conflict(6, (10, 6), (12, 6)))

    def test_init_from_starts_a_new_run_from_given_weights(self):
        """--init-from loads the weights into a fresh run (learning rate 0: one step leaves the parameters
        exactly as loaded, so last.pt's must equal the source's bit for bit; BatchNorm's running statistics
        move with every training-mode forward pass and are not compared), and refuses weights of another
        config."""
        import torch
        src = self.fresh_run("init-src")
        self.assertEqual(train.main(self.common(src, "focal") + ["--max-steps", "2"]), 0)
        dst = self.fresh_run("init-dst")
        args = self.common(dst, "mse") + ["--max-steps", "1", "--lr", "0", "--init-from",
                                          os.path.join(src, "last.pt")]
        self.assertEqual(train.main(args), 0)
        a = torch.load(os.path.join(src, "last.pt"))["model"]
        b = torch.load(os.path.join(dst, "last.pt"))["model"]
        self.assertEqual(a.keys(), b.keys())
        params = [k for k in a if "running_" not in k and "num_batches_tracked" not in k]
        self.assertGreater(len(params), 10)
        for k in params:
            self.assertTrue(torch.equal(a[k], b[k]), k)
        with open(os.path.join(dst, "run.json")) as f:
            self.assertEqual(json.load(f)["args"]["init_from"], os.path.join(src, "last.pt"))
        bad = os.path.join(self.work, "other-config.pt")
        torch.save({"model": a, "config": {"name": "other"}}, bad)
        with self.assertRaises(SystemExit):
            train.main(self.common(self.fresh_run("init-bad"), "mse") + ["--max-steps", "1", "--init-from", bad])

    def test_recalibrated_batchnorm_keeps_the_weights_and_the_loss(self):
        """recalibrate_bn changes only BatchNorm's running statistics (every other tensor bit for bit), is
        deterministic for a seed, keeps the source's subgoal loss, and the export loads its output."""
        import torch
        src = self.fresh_run("bn-src")
        self.assertEqual(train.main(self.common(src, "focal") + ["--max-steps", "2"]), 0)
        outs = [os.path.join(self.work, f"bn-{i}.pt") for i in range(2)]
        for out in outs:
            self.assertEqual(recalibrate_bn.main(["--checkpoint", os.path.join(src, "last.pt"), "--data", self.data,
                                                  "--out", out, "--samples", "4", "--batch-size", "2",
                                                  "--val-samples", "2", "--threads", "2"]), 0)
        a = torch.load(os.path.join(src, "last.pt"))["model"]
        b, c = (torch.load(o) for o in outs)
        self.assertEqual(a.keys(), b["model"].keys())
        stats = [k for k in a if "running_" in k]
        self.assertGreater(len(stats), 10)
        for k in a:
            if "running_" in k:
                self.assertTrue(torch.equal(b["model"][k], c["model"][k]), k)  # same seed, same statistics
            elif "num_batches_tracked" not in k:
                self.assertTrue(torch.equal(a[k], b["model"][k]), k)
        self.assertTrue(any(not torch.equal(a[k], b["model"][k]) for k in stats))
        self.assertEqual(b["args"]["subgoal_loss"], "focal")
        self.assertEqual(b["bn_recalibration"]["samples"], 4)
        self.assertIn("val_free_iou_forecast", b["bn_recalibration"]["validation_after"])
        # What the export reads (export.export itself is exercised above; a 2-step model's class margins are
        # too thin for its bf16 agreement check to be meaningful here).
        model, cfg, ck = export.load_model(outs[0])
        self.assertFalse(model.training)
        loaded = model.state_dict()
        for k in stats:  # the export serves the re-estimated statistics, not the source's
            self.assertTrue(torch.equal(loaded[k], b["model"][k].float()), k)
        self.assertEqual(export._run_args(outs[0], ck)["subgoal_loss"], "focal")
        with self.assertRaises(SystemExit):  # more records than the split has
            recalibrate_bn.main(["--checkpoint", os.path.join(src, "last.pt"), "--data", self.data,
                                 "--out", outs[1], "--samples", "100000"])


if __name__ == "__main__":
    unittest.main()
