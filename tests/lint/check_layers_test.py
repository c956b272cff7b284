#!/usr/bin/env python3
"""scripts/check-layers against the tree and against planted bad includes in a temporary tree
(docs/development.md, "Layers")."""

import pathlib
import shutil
import subprocess
import sys
import tempfile
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CHECKER = ROOT / "scripts" / "check-layers"


def run(*args):
    return subprocess.run([sys.executable, str(CHECKER), *args], capture_output=True, text=True)


class CheckLayers(unittest.TestCase):
    def setUp(self):
        self.tree = pathlib.Path(tempfile.mkdtemp(prefix="check-layers-"))
        (self.tree / "docs").mkdir()
        shutil.copy(ROOT / "docs" / "development.md", self.tree / "docs" / "development.md")

    def tearDown(self):
        shutil.rmtree(self.tree)

    def plant(self, relative, text):
        path = self.tree / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)

    def check(self, *extra):
        return run("--root", str(self.tree), *extra)

    def test_the_tree_passes_with_its_header_closure(self):
        result = run("--closure")
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)

    def test_an_allowed_include_passes(self):
        self.plant("procedures/a.hpp", '#pragma once\n#include "devices/clock.hpp"\n')
        self.plant("devices/clock.hpp", "#pragma once\n")
        result = self.check()
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)

    def test_an_upward_include_fails_naming_file_line_and_edge(self):
        self.plant("procedures/a.cpp", '// one\n#include <string>\n#include "bench/run.hpp"\n')
        result = self.check()
        self.assertEqual(result.returncode, 1)
        self.assertIn('procedures/a.cpp:3: includes "bench/run.hpp": layer procedures -> layer '
                      "bench is not an edge", result.stdout)

    def test_procedures_including_a_driver_fails(self):
        self.plant("procedures/b.hpp", '#pragma once\n#include "devices/config/bench_config.hpp"\n')
        self.plant("reports/c.cpp", '#include "devices/can/transport.hpp"\n')
        result = self.check()
        self.assertEqual(result.returncode, 1)
        self.assertIn("procedures/b.hpp:2:", result.stdout)
        self.assertIn("layer procedures -> layer devices-config", result.stdout)
        self.assertIn("reports/c.cpp:1:", result.stdout)
        self.assertIn("layer reports -> layer devices-can", result.stdout)

    def test_procedures_may_read_yaml_through_the_reader(self):
        self.plant("procedures/d.cpp", '#include "devices/config/yaml_node.hpp"\n')
        self.assertEqual(self.check().returncode, 0)

    def test_a_sealed_header_pulling_in_a_forbidden_header_fails_the_closure(self):
        self.plant("devices/leak.hpp", "#pragma once\n#include <linux/can.h>\n")
        self.plant("procedures/e.hpp", '#pragma once\n#include "devices/leak.hpp"\n')
        self.assertEqual(self.check().returncode, 0)  # the edge itself is allowed
        result = self.check("--closure", f"--flags=-I{self.tree}")
        self.assertEqual(result.returncode, 1)
        self.assertIn("procedures/e.hpp: pulls in <linux/can.h>", result.stdout)


if __name__ == "__main__":
    unittest.main()
