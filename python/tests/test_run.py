"""The package against files whose content the test knows exactly (no Rust needed): run with
`python3 -m unittest discover python/tests` (PYTHONPATH=python or the package installed)."""

import os
import tempfile
import unittest
import warnings

import flexarm


class ReadRun(unittest.TestCase):
    def write(self, text: str) -> str:
        fd, path = tempfile.mkstemp(suffix=".csv")
        with os.fdopen(fd, "w") as f:
            f.write(text)
        self.addCleanup(os.remove, path)
        return path

    def test_names_units_and_exact_values(self):
        values = [0.1 + 0.2, 1e-300, -2.5, 0.009000000000000001]
        rows = "".join(f"{i * 0.001!r},{v!r},{-v!r}\n" for i, v in enumerate(values))
        path = self.write("t [s],yc_tip1 [rad],sg1 [µε]\n" + rows)
        run = flexarm.read_run(path)
        self.assertEqual(list(run.columns), ["t", "yc_tip1", "sg1"])
        self.assertEqual(run.attrs["units"], {"t": "s", "yc_tip1": "rad", "sg1": "µε"})
        self.assertEqual(list(run["yc_tip1"]), values)
        self.assertEqual(list(run["sg1"]), [-v for v in values])

    def test_a_row_cut_short_is_left_out_with_a_warning(self):
        path = self.write("t [s],u_u1 [V]\n0,1.5\n0.001,2.5\n0.002,3")
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            run = flexarm.read_run(path)
        self.assertEqual(len(run), 2)
        self.assertIn("no end of line", str(w[0].message))

    def test_duplicate_columns_are_refused(self):
        path = self.write("t [s],pot1 [rad],pot1 [rad]\n0,1,2\n")
        with self.assertRaisesRegex(ValueError, "duplicate columns \\['pot1'\\]"):
            flexarm.read_run(path)

    def test_header_cells(self):
        self.assertEqual(flexarm.split_header_cell("fault [1]"), ("fault", "1"))
        self.assertEqual(flexarm.split_header_cell("odd"), ("odd", ""))


class Events(unittest.TestCase):
    def test_events_file(self):
        fd, path = tempfile.mkstemp(suffix=".jsonl")
        with os.fdopen(fd, "w") as f:
            f.write('{"seq":3,"kind":"fault","kind_code":2,"state":"fault","fault":4,"command_id":0,"reason":"x"}\n')
        self.addCleanup(os.remove, path)
        ev = flexarm.read_events(path)
        self.assertEqual(ev.loc[0, "kind"], "fault")
        self.assertEqual(int(ev.loc[0, "fault"]), 4)


if __name__ == "__main__":
    unittest.main()
