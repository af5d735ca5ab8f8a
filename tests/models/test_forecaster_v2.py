"""Forecaster v2 tooling: the mirror augmentation, the subgoal losses and decodings, the exported heatmap.

Expected values, derived by hand:
- Mirror (y -> -y) of a 240 x 240 record: the centre of row r is y = (r - 119.5) * 0.1 and -y is the centre
  of row 239 - r, so cell (r, c) moves to (239 - r, c): (0, 5) -> (239, 5), (100, 120) -> (139, 120),
  (239, 0) -> (0, 0), (119, 7) -> (120, 7). G2 (3.05, 1.25) -> (3.05, -1.25), G1 (1.0, -0.5) -> (1.0, 0.5).
  Instructions "left 3 medium" + "straight 6 short" = [[2, 3, 2], [1, 6, 1], [0, 0, 0]] mirror to
  [[3, 3, 2], [1, 6, 1], [0, 0, 0]] ("right 3 medium" + "straight 6 short"), whose encoding has ones at
  2 (right), 3 + 3 - 1 = 5 (severity 3), 9 + 2 - 1 = 10 (medium); 12 (straight), 12 + 3 + 6 - 1 = 20
  (severity 6), 12 + 9 = 21 (short); the third slot stays zero.
  G2's Gaussian peaks at row 1.25 / 0.1 + 119.5 = 132, col 3.05 / 0.1 + 119.5 = 150; the mirrored one at
  row -12.5 + 119.5 = 107 = 239 - 132.
- Each loss is lower for logits peaked at the target than for the same peak 3 m away: for mse, sigmoid
  near 1 where the target is ~1 beats sigmoid near 1 where it is ~0; for spatial-ce the cross-entropy
  -sum t log q is smallest when q puts its mass where t has it; for focal the positive term -(1-p)^2 log p
  is small only with p large at G2's cell.
- Map losses on two cells (train.map_losses, class weights 1, 2, 5, known-cell weight 0.5): cell A known in
  Level-1, target free, logits (0, 0, 0), so p = 1/3 each and -log p = ln 3; cell B in the forecast region,
  target occupied, logits (0, 0, ln 2), so p = (1/4, 1/4, 1/2) and -log p = ln 2. Weights: A 2 * 0.5 = 1,
  B 5 * 1 = 5, cross-entropy (ln 3 + 5 ln 2) / 6. Dice with A counting 0.5 and B 1: unknown I = 0,
  P = 0.5 / 3 + 1 / 4 = 5 / 12, T = 0, ratio 1 / (17 / 12) = 12 / 17; free I = 0.5 / 3 = 1 / 6, P = 5 / 12,
  T = 0.5, ratio (4 / 3) / (23 / 12) = 16 / 23; occupied I = 1 / 2, P = 0.5 / 3 + 1 / 2 = 2 / 3, T = 1,
  ratio 2 / (8 / 3) = 3 / 4; Dice = 1 - (12 / 17 + 16 / 23 + 3 / 4) / 3.
- Soft-argmax inside the mode on two peaks: logits 5 at cells (100, 100) and (100, 101), 4.9 on the 3 x 3
  block around (200, 50), -50 elsewhere. The argmax is (100, 100); within 1 m (10 cells) of it only the two
  main cells carry weight (the others exp(-55) ~ 1e-24), so the result is their centroid: row 100,
  col 100.5 -> x = (100.5 + 0.5 - 120) * 0.1 = -1.9 m, y = (100 + 0.5 - 120) * 0.1 = -1.95 m. The global
  softmax mean sits between the peaks, 9 * e^-0.1 / (2 + 9 e^-0.1) = 80% of the way to the second one.
- compact-skip (networks.FullResHead): the branch's 3x3 convolution and the head's 3x3 convolution make a
  5 x 5 receptive field at full resolution, and the 1x1 output adds none, so with the decoder's features
  held fixed, changing input cell (r, c) changes the head's output exactly on rows r-2..r+2 and columns
  c-2..c+2 (with random weights every one of those 25 cells moves). widen_state_dict puts zeros on the
  branch's slice of the head convolution, so each output is the compact model's: the zero terms add
  nothing to the sums.
"""
import os
import sys
import unittest

import numpy as np
import torch

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "models"))

from pace_models import augment, dataset, encoding, eval_forecast, networks, subgoal, train  # noqa: E402


def hand_record():
    l1 = np.full((240, 240), -1, dtype=np.int8)
    l1[0, 5] = 1
    l1[100, 120] = 0
    l1[239, 0] = 0
    l2 = l1.copy()
    l2[119, 7] = 1
    return {"level1": l1, "level2": l2,
            "subgoal_l1": np.array([1.0, -0.5], dtype=np.float32),
            "subgoal_l2": np.array([3.05, 1.25], dtype=np.float32),
            "instructions": np.array([[2, 3, 2], [1, 6, 1], [0, 0, 0]], dtype=np.int8)}


class MirrorTest(unittest.TestCase):
    def test_mirror_equals_hand_made_mirror(self):
        rec = hand_record()
        m = augment.mirror_record(rec)
        want_l1 = np.full((240, 240), -1, dtype=np.int8)
        want_l1[239, 5] = 1
        want_l1[139, 120] = 0
        want_l1[0, 0] = 0
        want_l2 = want_l1.copy()
        want_l2[120, 7] = 1
        np.testing.assert_array_equal(m["level1"], want_l1)
        np.testing.assert_array_equal(m["level2"], want_l2)
        self.assertEqual(m["level1"].dtype, np.int8)
        np.testing.assert_array_equal(m["subgoal_l1"], np.array([1.0, 0.5], dtype=np.float32))
        np.testing.assert_array_equal(m["subgoal_l2"], np.array([3.05, -1.25], dtype=np.float32))
        np.testing.assert_array_equal(m["instructions"], np.array([[3, 3, 2], [1, 6, 1], [0, 0, 0]]))
        want_enc = np.zeros(36, dtype=np.float32)
        want_enc[[2, 5, 10, 12, 20, 21]] = 1.0
        np.testing.assert_array_equal(encoding.encode(m["instructions"]), want_enc)
        # The same mirror applied on the encoding form.
        np.testing.assert_array_equal(augment.mirror_encoding(encoding.encode(rec["instructions"])), want_enc)
        enc_t = torch.from_numpy(encoding.encode_batch(rec["instructions"][None]))
        np.testing.assert_array_equal(augment.mirror_encoding(enc_t).numpy()[0], want_enc)
        # The original is untouched.
        self.assertEqual(rec["level1"][0, 5], 1)
        self.assertEqual(rec["instructions"][0, 0], 2)

    def test_heatmap_target_mirrors(self):
        rec = hand_record()
        m = augment.mirror_record(rec)
        h = dataset.gaussian_heatmaps(rec["subgoal_l2"][None], 5.0)[0]
        hm = dataset.gaussian_heatmaps(m["subgoal_l2"][None], 5.0)[0]
        self.assertEqual(np.unravel_index(np.argmax(h), h.shape), (132, 150))
        self.assertEqual(np.unravel_index(np.argmax(hm), hm.shape), (107, 150))
        np.testing.assert_allclose(hm, h[::-1], atol=1e-6)
        np.testing.assert_allclose(augment.mirror_record({"heatmap": h})["heatmap"], hm, atol=1e-6)
        ht = torch.from_numpy(h[None])
        np.testing.assert_allclose(augment.mirror_record({"heatmap": ht})["heatmap"].numpy()[0], hm, atol=1e-6)

    def test_mirror_twice_is_identity(self):
        rec = hand_record()
        rec["encoding"] = encoding.encode(rec["instructions"])
        twice = augment.mirror_record(augment.mirror_record(rec))
        self.assertEqual(set(twice), set(rec))
        for k in rec:
            np.testing.assert_array_equal(twice[k], rec[k], err_msg=k)
        # Every direction value, including unspecified (0) and out-of-range ones, round-trips.
        t = np.array([[[d, 4, 3], [0, 0, 0], [d, 0, 0]] for d in range(5)])
        np.testing.assert_array_equal(augment.mirror_instructions(augment.mirror_instructions(t)), t)
        np.testing.assert_array_equal(augment.mirror_instructions(t)[:, 0, 0], [0, 1, 3, 2, 4])

    def test_batch_mirror_touches_only_masked_samples(self):
        a, b = hand_record(), augment.mirror_record(hand_record())
        batch = {k: np.stack([a[k], a[k]]) for k in a}
        out = augment.mirror_some(batch, [False, True])
        for k in a:
            np.testing.assert_array_equal(out[k][0], a[k], err_msg=k)
            np.testing.assert_array_equal(out[k][1], b[k], err_msg=k)
        np.testing.assert_array_equal(batch["level1"][1], a["level1"])  # input unchanged

    def test_probability_zero_draws_nothing(self):
        g = torch.Generator().manual_seed(5)
        batch = {k: v[None] for k, v in hand_record().items()}
        self.assertIs(augment.random_mirror(batch, 0.0, g), batch)
        fresh = torch.Generator().manual_seed(5)
        self.assertEqual(torch.rand(1, generator=g).item(), torch.rand(1, generator=fresh).item())

    def test_unknown_entry_is_refused(self):
        with self.assertRaises(ValueError):
            augment.mirror_record({"pose": np.zeros(3)})


def peaked_logits(point_m, sigma_cells=5.0, height=8.0, base=-6.0):
    """Logits with a Gaussian bump of the given height at a point (a plausible trained output)."""
    g = dataset.gaussian_heatmaps(np.asarray([point_m], dtype=np.float32), sigma_cells)
    return torch.from_numpy(base + height * g)


class SubgoalLossTest(unittest.TestCase):
    def test_each_loss_is_lower_at_the_target(self):
        g2 = np.array([[3.05, 1.25]], dtype=np.float32)
        at = peaked_logits(g2[0])
        elsewhere = peaked_logits(g2[0] + np.array([0.0, -3.0]))
        for kind in subgoal.LOSSES:
            with self.subTest(kind):
                good = subgoal.loss(kind, at, g2, 5.0).item()
                bad = subgoal.loss(kind, elsewhere, g2, 5.0).item()
                self.assertTrue(np.isfinite(good) and np.isfinite(bad))
                self.assertLess(good, bad)

    def test_spatial_ce_minimum_is_the_target_entropy(self):
        g2 = np.array([[0.55, -2.0]], dtype=np.float32)
        t = dataset.gaussian_heatmaps(g2, 5.0)
        tn = t / t.sum()
        logits = torch.from_numpy(np.log(np.maximum(tn, 1e-30)))  # softmax(log tn) = tn (far cells: ~0)
        nz = tn > 0
        entropy = float(-(tn[nz] * np.log(tn[nz])).sum())
        self.assertAlmostEqual(subgoal.loss("spatial-ce", logits, g2, 5.0).item(), entropy, places=3)
        self.assertAlmostEqual(subgoal.loss("spatial-ce", logits + 7.0, g2, 5.0).item(), entropy, places=3)

    def test_focal_positive_cell_is_the_cell_containing_g2(self):
        np.testing.assert_array_equal(subgoal.positive_cells(np.array([[3.05, 1.25], [0.0, -0.01], [-12.0, 11.99]])),
                                      [[132, 150], [119, 120], [239, 0]])


class MapLossTest(unittest.TestCase):
    def two_cells(self):
        logits = torch.zeros(1, 3, 1, 2)
        logits[0, 2, 0, 1] = float(np.log(2.0))
        target = torch.tensor([[[1, 2]]])      # free, occupied (channel = cell value + 1)
        level1 = torch.tensor([[[0, -1]]])     # A known free, B unknown (forecast region)
        return logits, target, level1

    def test_weighted_losses_by_hand(self):
        logits, target, level1 = self.two_cells()
        ce, dice = train.map_losses(logits, target, level1, (1.0, 2.0, 5.0), known_cell_weight=0.5)
        self.assertAlmostEqual(ce.item(), (np.log(3.0) + 5 * np.log(2.0)) / 6, places=6)
        self.assertAlmostEqual(dice.item(), 1 - (12 / 17 + 16 / 23 + 3 / 4) / 3, places=6)

    def test_unit_weight_is_the_paper_loss(self):
        logits, target, level1 = self.two_cells()
        ce, dice = train.map_losses(logits, target, level1, (1.0, 2.0, 5.0), known_cell_weight=1.0)
        # torch's weighted mean: (2 ln 3 + 5 ln 2) / 7; the unweighted Dice ratios 1 / (7 / 12 + 1),
        # (2 / 3 + 1) / (7 / 12 + 1 + 1), (1 + 1) / (5 / 6 + 1 + 1)
        self.assertAlmostEqual(ce.item(), (2 * np.log(3.0) + 5 * np.log(2.0)) / 7, places=6)
        self.assertAlmostEqual(dice.item(), 1 - (12 / 19 + 20 / 31 + 12 / 17) / 3, places=6)
        # with every cell in the forecast region, the weighted path is the same loss
        all_region = torch.full_like(level1, -1)
        a = train.map_losses(logits, target, all_region, (1.0, 2.0, 5.0), known_cell_weight=1.0)
        b = train.map_losses(logits, target, all_region, (1.0, 2.0, 5.0), known_cell_weight=0.25)
        for x, y in zip(a, b):
            self.assertAlmostEqual(x.item(), y.item(), places=6)

    def test_bad_weights_are_refused(self):
        for bad in (["--class-weights", "1,2"], ["--class-weights", "1,x,5"], ["--class-weights", "1,0,5"],
                    ["--known-cell-weight", "0"], ["--known-cell-weight", "1.5"]):
            with self.subTest(bad), self.assertRaises(SystemExit):
                train.main(["--data", "unused", "--out", "unused"] + bad)


class EvalForecastTest(unittest.TestCase):
    def _grids(self, free_cells_pred, free_cells_true):
        """4 x 4 grids, Level-1 all unknown (everything is forecast region): predicted / true free on the
        given flat indices, occupied elsewhere."""
        pred = np.ones(16, np.int8)
        pred[free_cells_pred] = 0
        truth = np.ones(16, np.int8)
        truth[free_cells_true] = 0
        return pred.reshape(4, 4), truth.reshape(4, 4), np.full((4, 4), -1, np.int8)

    def test_metrics_and_bootstrap_by_hand(self):
        acc = eval_forecast.Accumulator("m")
        # Sample A: free {0, 1} predicted, {0, 1, 2} true: free inter 2, union 3. Sample B: free {0} both:
        # inter 1, union 1. Summed: free IoU (2 + 1) / (3 + 1) = 0.75. Subgoal errors 0.5 and 3.0 m.
        p, t, l1 = self._grids([0, 1], [0, 1, 2])
        acc.add(p, t, l1, (0.5, 0.0), np.zeros(2))
        p, t, l1 = self._grids([0], [0])
        acc.add(p, t, l1, (0.0, 3.0), np.zeros(2))
        row = acc.result(bootstrap=200, seed=3)
        self.assertEqual(row["forecast_iou_free"], 0.75)
        self.assertEqual(row["subgoal_err_median_m"], 1.75)
        self.assertEqual(row["subgoal_within_1m"], 0.5)
        # Resamples of two samples: {A, A} 2/3, {A, B} 0.75, {B, B} 1: the interval stays inside [2/3, 1].
        lo, hi = row["forecast_iou_free_ci95"]
        self.assertGreaterEqual(lo, 0.6666)
        self.assertLessEqual(hi, 1.0)
        self.assertLessEqual(lo, 0.75)
        self.assertGreaterEqual(hi, 0.75)
        # Identical samples: the interval collapses onto the value.
        same = eval_forecast.Accumulator("s")
        for _ in range(5):
            p, t, l1 = self._grids([0, 1], [0, 1, 2])
            same.add(p, t, l1, (0.5, 0.0), np.zeros(2))
        r = same.result(bootstrap=50)
        self.assertEqual(r["forecast_iou_free_ci95"], [0.6667, 0.6667])
        self.assertEqual(r["subgoal_err_median_m_ci95"], [0.5, 0.5])

    def test_gallery_row_has_labels_and_legend(self):
        panels = [np.zeros((240, 240, 3), np.uint8) for _ in range(4)]
        img = eval_forecast.gallery_row(panels, np.array([1.0, 0.0]), np.array([2.0, 1.0]),
                                        np.array([-1.0, 0.0]), np.array([3.0, 2.0]))
        self.assertEqual(img.shape, (12 + 240 + 12, 4 * 240 + 3 * 4, 3))
        self.assertTrue((img[:12] != 255).any())   # header text drawn
        self.assertTrue((img[-12:] != 255).any())  # legend drawn


class DecodingTest(unittest.TestCase):
    def two_peaks(self):
        lg = np.full((240, 240), -50.0)
        lg[100, 100] = lg[100, 101] = 5.0
        lg[199:202, 49:52] = 4.9
        return lg

    def test_soft_argmax_in_mode_returns_the_main_peaks_centroid(self):
        lg = self.two_peaks()
        p, share = subgoal.soft_argmax_in_mode(lg, radius_m=1.0)
        self.assertAlmostEqual(p[0], -1.9, places=9)
        self.assertAlmostEqual(p[1], -1.95, places=9)
        self.assertAlmostEqual(share, 2.0 / (2.0 + 9.0 * np.exp(-0.1)), places=9)
        np.testing.assert_allclose(subgoal.decode(lg, "soft-argmax"), p)
        # The global soft-argmax is pulled far off towards the second peak.
        w = np.exp(lg - lg.max())
        rr, cc = np.mgrid[0:240, 0:240]
        glob = np.array([((w * cc).sum() / w.sum() + 0.5 - 120) * 0.1, ((w * rr).sum() / w.sum() + 0.5 - 120) * 0.1])
        self.assertGreater(np.linalg.norm(glob - p), 5.0)

    def test_argmax_decoding_is_the_runtime_peak(self):
        lg = peaked_logits([3.05, 1.25]).numpy()[0]
        for activation in ("sigmoid", "spatial-softmax"):
            p = subgoal.decode(lg, "argmax", activation)
            np.testing.assert_allclose(p, [3.05, 1.25], atol=0.02)
        heat = subgoal.heatmap_from_logits(torch.from_numpy(lg), "sigmoid").numpy()
        np.testing.assert_allclose(subgoal.decode(lg, "argmax"), dataset.heatmap_peak_m(heat)[0], atol=1e-9)

    def test_logits_from_heatmap_inverts_both_activations(self):
        lg = torch.from_numpy(self.two_peaks()[None])
        for activation in ("sigmoid", "spatial-softmax"):
            h = subgoal.heatmap_from_logits(lg, activation).numpy()[0]
            back = subgoal.logits_from_heatmap(h, activation)
            near = lg.numpy()[0] > 0  # where float32 keeps the values apart
            d = back[near] - lg.numpy()[0][near]
            self.assertLess(np.ptp(d), 1e-4, activation)  # equal up to one additive constant


class ExportedHeatmapTest(unittest.TestCase):
    def test_spatial_softmax_graph_decodes_like_the_logits(self):
        torch.manual_seed(0)
        model = networks.Forecaster(networks.CONFIGS["compact"]).eval()
        rng = np.random.default_rng(1)
        l1 = torch.from_numpy(rng.integers(-1, 2, size=(1, 240, 240)).astype(np.int8))
        enc = torch.from_numpy(encoding.encode_batch(np.array([[[2, 3, 2], [1, 6, 1], [0, 0, 0]]])))
        with torch.no_grad():
            _, logits = model(networks.one_hot_grid(l1), enc)
            sig = networks.ExportedForecaster(model, "sigmoid")(l1, enc)[2]
            soft = networks.ExportedForecaster(model, "spatial-softmax")(l1, enc)[2]
            served = networks.ServingForecaster(model, torch.float32, "spatial-softmax")(l1, enc)[2]
        np.testing.assert_allclose(sig.numpy(), torch.sigmoid(logits).numpy(), atol=1e-6)
        self.assertAlmostEqual(float(soft.sum()), 1.0, places=4)
        self.assertEqual(int(soft.flatten().argmax()), int(logits.flatten().argmax()))
        self.assertEqual(int(sig.flatten().argmax()), int(logits.flatten().argmax()))
        np.testing.assert_allclose(served.numpy(), soft.numpy(), rtol=1e-4, atol=1e-9)


class RecalibrateBatchNormTest(unittest.TestCase):
    """recalibrate_bn.recalibrate on two BatchNorm layers in a row (no affine parameters), inputs x = [1, 2, 3]
    and [5, 7, 9] in two batches. By hand: stage 1's running mean is the mean of the batch means,
    (2 + 7) / 2 = 4.5, its variance the mean of the unbiased batch variances, (1 + 4) / 2 = 2.5. Stage 2 sees
    stage 1 in eval mode, (x - 4.5) / s with s^2 = 2.5 + eps: batch means -2.5 / s and 2.5 / s, variances
    1 / s^2 and 4 / s^2, so mean 0 and variance 2.5 / s^2 ~ 1.0. Had stage 1 run in train mode (both at
    once), stage 2 would see each batch normalised by its own statistics, [-1, 0, 1] / sqrt(2/3) and
    [-2, 0, 2] / sqrt(8/3), variance 1.5 in both: the order matters and is pinned here."""

    def test_statistics_by_hand(self):
        import torch.nn as nn
        from pace_models import recalibrate_bn
        bn1, bn2 = nn.BatchNorm1d(1, affine=False), nn.BatchNorm1d(1, affine=False)
        model = nn.Sequential(bn1, bn2)
        batches = [(torch.tensor([[1.0], [2.0], [3.0]]),), (torch.tensor([[5.0], [7.0], [9.0]]),)]
        self.assertEqual(recalibrate_bn.recalibrate(model, [bn1, bn2], lambda: iter(batches)), [2, 2])
        eps = bn1.eps
        self.assertAlmostEqual(float(bn1.running_mean), 4.5, places=6)
        self.assertAlmostEqual(float(bn1.running_var), 2.5, places=6)
        self.assertAlmostEqual(float(bn2.running_mean), 0.0, places=6)
        self.assertAlmostEqual(float(bn2.running_var), 2.5 / (2.5 + eps), places=6)
        self.assertFalse(model.training or bn1.training or bn2.training)
        self.assertEqual((bn1.momentum, bn2.momentum), (0.1, 0.1))


class FullResSkipTest(unittest.TestCase):
    def test_branch_reaches_exactly_the_5x5_around_a_cell(self):
        torch.manual_seed(0)
        head = networks.FullResHead(4, 3, 8, 3).eval()
        x = torch.randn(1, 4, 8, 8)
        inp = torch.randn(1, 3, 16, 16)
        changed = inp.clone()
        changed[0, :, 7, 9] += 1.0
        with torch.no_grad():
            diff = (head(x, changed) - head(x, inp)).abs().amax(dim=1)[0]
        moved = torch.nonzero(diff > 1e-6).tolist()
        self.assertEqual(moved, [[r, c] for r in range(5, 10) for c in range(7, 12)])

    def test_widened_compact_weights_give_the_compact_outputs(self):
        torch.manual_seed(1)
        compact = networks.Forecaster(networks.CONFIGS["compact"]).eval()
        for m in compact.modules():
            if isinstance(m, networks.FiLM):
                torch.nn.init.normal_(m.proj.weight, std=0.05)
        cfg = networks.CONFIGS["compact-skip"]
        skip = networks.Forecaster(cfg).eval()
        self.assertTrue(networks.widens_to(networks.CONFIGS["compact"].to_json(), cfg))
        self.assertFalse(networks.widens_to(networks.CONFIGS["paper"].to_json(), cfg))
        skip.load_state_dict(networks.widen_state_dict(compact.state_dict(), skip.state_dict()))
        rng = np.random.default_rng(3)
        level1 = torch.from_numpy(rng.integers(-1, 2, size=(2, 240, 240)).astype(np.int8))
        enc = torch.rand(2, encoding.ENCODING_SIZE)
        with torch.no_grad():
            want = compact(networks.one_hot_grid(level1), enc)
            got = skip(networks.one_hot_grid(level1), enc)
        for w, g in zip(want, got):
            self.assertLess(float((w - g).abs().max()), 1e-5)
        head = skip.map_net.head
        self.assertEqual(float(head.conv.weight[:, cfg.widths[0]:].abs().max()), 0.0)
        self.assertGreater(float(head.skip[0].weight.abs().max()), 0.0)  # the branch can learn

    def test_widen_refuses_what_is_not_a_compact_model(self):
        target = networks.Forecaster(networks.CONFIGS["compact-skip"]).state_dict()
        state = networks.Forecaster(networks.CONFIGS["compact"]).state_dict()
        state["map_net.head.1.weight"] = torch.zeros(1)
        with self.assertRaisesRegex(ValueError, "not a compact head parameter"):
            networks.widen_state_dict(state, target)
        paper = networks.Forecaster(networks.CONFIGS["paper"]).state_dict()
        with self.assertRaisesRegex(ValueError, "no counterpart"):
            networks.widen_state_dict(paper, target)

    def test_configs_record_the_branch_only_where_it_is(self):
        self.assertNotIn("full_res_skip", networks.CONFIGS["compact"].to_json())
        d = networks.CONFIGS["compact-skip"].to_json()
        self.assertEqual(d["full_res_skip"], 8)
        self.assertEqual(networks.NetConfig.from_json(d), networks.CONFIGS["compact-skip"])
        with self.assertRaisesRegex(ValueError, "stride-2 stem"):
            networks.FilmUNet(networks.NetConfig(name="x", full_res_skip=4), 3, 3)


if __name__ == "__main__":
    unittest.main()
