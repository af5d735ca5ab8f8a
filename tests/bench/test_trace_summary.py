"""bench/nav/trace_summary.py on a trace small enough to count by hand.

Case a, top speed 3, five periods with v = 3.0, 2.995, 2.6, 1.0, -1.0: at top 2 (3.0 and 2.995 >= 2.99),
within 0.5 below 1 (2.6), backing 1 (-1.0 < -0.5), backwards 1.0 m/s * 0.1 s = 0.1 m.
Case b, top speed 2, two periods, v = -0.4 and 2.0: at top 1, backing 0 (-0.4 is slower than 0.5 m/s),
backwards 0.04 m.
Medians: case a, cmd_v 2.9, 3.0, 2.7, 1.5, 0.0 sorted 0.0 1.5 2.7 2.9 3.0 -> 2.7; free_rollouts 10, 500, 3, 7,
1024 sorted 3 7 10 500 1024 -> 10. Case b, two periods: the mean of the middle two, cmd_v (1.0 + 2.0) / 2 =
1.5, free (0 + 9) / 2 = 4.5.
"""
import os
import sys
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench", "nav"))

import trace_summary  # noqa: E402


class TraceSummaryTest(unittest.TestCase):
    def test_by_hand(self):
        rows = [{"case": "a", "speed": "3.000000", "v": v} for v in ("3.0", "2.995", "2.6", "1.0", "-1.0")]
        rows += [{"case": "b", "speed": "2.000000", "v": v} for v in ("-0.4", "2.0")]
        table = trace_summary.summarise(rows)
        n, top, near, back, metres = table[("a", 3.0)]
        self.assertEqual(n, 5)
        self.assertAlmostEqual(top, 2 / 5)
        self.assertAlmostEqual(near, 1 / 5)
        self.assertAlmostEqual(back, 1 / 5)
        self.assertAlmostEqual(metres, 0.1)
        n, top, near, back, metres = table[("b", 2.0)]
        self.assertEqual((n, top, near, back), (2, 0.5, 0.0, 0.0))
        self.assertAlmostEqual(metres, 0.04)

    def test_medians_by_hand(self):
        rows = [{"case": "a", "speed": "3.000000", "cmd_v": c, "free_rollouts": f}
                for c, f in (("2.9", "10"), ("3.0", "500"), ("2.7", "3"), ("1.5", "7"), ("0.0", "1024"))]
        rows += [{"case": "b", "speed": "2.000000", "cmd_v": c, "free_rollouts": f} for c, f in (("1.0", "0"), ("2.0", "9"))]
        mid = trace_summary.medians(rows)
        self.assertAlmostEqual(mid[("a", 3.0)][0], 2.7)
        self.assertEqual(mid[("a", 3.0)][1], 10)
        self.assertAlmostEqual(mid[("b", 2.0)][0], 1.5)
        self.assertEqual(mid[("b", 2.0)][1], 4.5)


if __name__ == "__main__":
    unittest.main()
