"""The Python instruction encoding against the shared vectors (the C++ side checks the same file)."""
import json
import os
import unittest

import numpy as np

from pace_models import encoding

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VECTORS = os.path.join(ROOT, "models", "encoding_vectors.json")


class EncodingVectorsTest(unittest.TestCase):
    def test_layout_constants(self):
        # 3 slots x (3 direction + 6 severity + 3 distance) = 36.
        self.assertEqual(encoding.SLOT_SIZE, 12)
        self.assertEqual(encoding.ENCODING_SIZE, 36)
        with open(VECTORS) as f:
            self.assertEqual(json.load(f)["encoding_size"], encoding.ENCODING_SIZE)

    def test_shared_vectors(self):
        with open(VECTORS) as f:
            cases = json.load(f)["cases"]
        self.assertGreaterEqual(len(cases), 5)
        for case in cases:
            with self.subTest(case["name"]):
                expected = np.zeros(encoding.ENCODING_SIZE, dtype=np.float32)
                expected[case["ones"]] = 1.0
                np.testing.assert_array_equal(encoding.encode(case["instructions"]), expected)

    def test_batch_matches_single(self):
        rows = np.array([[[3, 2, 1], [0, 0, 0], [0, 0, 0]], [[1, 6, 3], [2, 1, 2], [0, 0, 0]]])
        batch = encoding.encode_batch(rows)
        self.assertEqual(batch.shape, (2, 36))
        np.testing.assert_array_equal(batch[1], encoding.encode([[1, 6, 3], [2, 1, 2]]))

    def test_out_of_range_values_leave_groups_empty(self):
        e = encoding.encode([[7, 9, -1]])
        self.assertEqual(e.sum(), 0.0)


if __name__ == "__main__":
    unittest.main()
