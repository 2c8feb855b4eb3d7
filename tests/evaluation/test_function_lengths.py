"""scripts/function_lengths.py: it measures a function from its signature to its closing brace,
and no C++ function of backend/, ins/, pipeline/ or apps/ is over 120 lines (Smoother::Solve, the
back-end's orchestrator, at most 80)."""
import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCRIPT = os.path.join(ROOT, "scripts", "function_lengths.py")


def lengths(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)


class FunctionLengthsTest(unittest.TestCase):
    def test_a_long_function_is_measured_and_refused(self):
        with tempfile.TemporaryDirectory() as folder:
            body = "".join(f"  x += {i};  // {{ not a brace\n" for i in range(125))
            with open(os.path.join(folder, "long.cc"), "w") as f:
                f.write("namespace a {\n\nint Short(int x) {\n  return x;\n}\n\n"
                        "double Foo::Long(int x,\n                 int y) {\n" + body + "  return x;\n}\n\n}\n")
            out = lengths("--max", "120", folder)
            self.assertEqual(out.returncode, 1, out.stdout + out.stderr)
            first = out.stdout.splitlines()[0].split()
            self.assertEqual(first[:2], ["129", "Long"])  # the unqualified name
            self.assertIn("Short", out.stdout)
            self.assertEqual(lengths("--max", "130", folder).returncode, 0)
            self.assertEqual(lengths("--max", "130", "--limit", "Long=100", folder).returncode, 1)

    def test_no_function_of_the_program_is_over_its_limit(self):
        folders = [os.path.join(ROOT, d) for d in ("backend", "ins", "pipeline", "apps")]
        out = lengths("--max", "120", "--limit", "Solve=80", *folders)
        self.assertEqual(out.returncode, 0, out.stderr)


if __name__ == "__main__":
    unittest.main()
