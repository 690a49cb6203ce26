"""The Python client and asrctl against a live server on the demo data (ASR_SERVER)."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
from asr_client import Client, ProblemError  # noqa: E402

SOURCE = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
ASRCTL = [sys.executable, os.path.join(HERE, "..", "asrctl")]
CUP = {"type": "Cup", "id": "1", "pose": {"position": [0.5, 0.1, 0.75], "orientation": [1, 0, 0, 0]}}
PLATE = {"type": "PlateDeep", "id": "1", "pose": {"position": [0.6, 0.0, 0.74], "orientation": [1, 0, 0, 0]}}
SESSION = {"environment": "story_1_all_in_schrank",
           "categories": ["Gedeck_Ende", "gedeck", "Gedeck_Schrank_2", "Spuelkorb_3"],
           "required_scenes": [{"category": "Gedeck_Schrank_2", "min_confidence": 0.85}],
           "robot": {"adapter": "sim", "start": {"x": -1.1, "y": -0.34, "theta": 1.92, "pan": 0, "tilt": -0.61}},
           "seed": 1}


def asrctl(*args):
    r = subprocess.run(ASRCTL + list(args), capture_output=True, text=True, timeout=600)
    return r.returncode, r.stdout, r.stderr


class ClientTest(unittest.TestCase):
    asr = Client()

    def test_lists_follow_every_page(self):
        names = [c["name"] for c in self.asr._pages("/v1/scene-categories", "scene_categories", page_size=2)]
        self.assertEqual(names, sorted(names))
        self.assertEqual(len(names), len(set(names)))
        self.assertIn("Gedeck_Schrank_2", names)
        self.assertEqual(names, [c["name"] for c in self.asr.list_categories()])

    def test_problems_carry_pointer_and_detail(self):
        self.asr.create_category("py_bad")
        bad = dict(CUP, pose={"position": [0, 0, 0], "orientation": [0, 0, 0, 0]})
        with self.assertRaises(ProblemError) as e:
            self.asr.add_demonstration("py_bad", [{"objects": [bad]}])
        self.assertEqual(e.exception.status, 422)
        self.assertEqual(e.exception.pointer, "/snapshots/0/objects/0/pose/orientation")
        self.assertIn("zero quaternion", e.exception.detail)
        with self.assertRaises(ProblemError) as e:
            self.asr.get_category("no_such_category")
        self.assertEqual(e.exception.status, 404)

    def test_learn_recognize_predict(self):
        self.asr.create_category("py_table")
        moved = dict(CUP, pose={"position": [0.52, 0.1, 0.75], "orientation": [1, 0, 0, 0]})
        self.asr.add_demonstration("py_table", [{"objects": [CUP, PLATE]}, {"objects": [moved, PLATE]}])
        self.assertEqual(len(self.asr.list_demonstrations("py_table")), 1)
        self.asr.learn("py_table")
        r = self.asr.recognize([CUP], ["py_table"], rater="simple")
        self.assertEqual(r["instances"][0]["category"], "py_table")
        self.assertAlmostEqual(r["instances"][0]["confidence"], 0.5)
        p = self.asr.predict({"objects": [CUP], "categories": ["py_table"], "sample_size": 5, "seed": 1})
        self.assertTrue(all(x["type"] == "PlateDeep" for x in p["predictions"]))

    def test_learning_job_with_progress(self):
        self.asr.create_category("py_opt")
        snapshots = []
        for k in range(8):
            d = 0.003 * k
            snapshots.append({"objects": [
                dict(CUP, pose={"position": [0.5 + d, 0.1, 0.75], "orientation": [1, 0, 0, 0]}),
                dict(PLATE, pose={"position": [0.6, 0.0 + d, 0.74], "orientation": [1, 0, 0, 0]}),
                {"type": "Fork", "id": "1", "pose": {"position": [0.7, 0.05, 0.74 + d], "orientation": [1, 0, 0, 0]}}]})
        self.asr.add_demonstration("py_opt", snapshots)
        job = self.asr.learn_job("py_opt", seed=3)
        self.assertIn(job["state"], ("queued", "running"))
        seen = []
        done = self.asr.wait_job(job["id"], seen.append)
        self.assertEqual(done["state"], "succeeded", done.get("error"))
        self.assertTrue(seen and seen[-1]["state"] == "succeeded")
        model = self.asr.get_model("py_opt")
        self.assertEqual(model["trainer"], "combinatorial")
        self.assertEqual(model["parameters"]["seed"], 3)
        self.assertEqual(model["relations"], done["result"]["relations"])
        self.assertIn(job["id"], [j["id"] for j in self.asr.list_jobs()])
        code, out, err = asrctl("--json", "learn", "py_opt", "--optimise", "--seed", "3")
        self.assertEqual(code, 0, err)
        self.assertEqual(json.loads(out)["result"]["relations"], model["relations"])  # same seed, same tree
        code, out, _ = asrctl("job", "show", json.loads(out)["id"])
        self.assertIn("succeeded", out)

    def test_object_types_and_imports(self):
        self.asr.put_object_type("PyMug", {"detection_seconds": 2.0})
        self.assertEqual(self.asr.patch_object_type("PyMug", {"rotation_invariant": True})["detection_seconds"], 2.0)
        self.assertIn("PyMug", [t["type"] for t in self.asr.list_object_types()])
        r = self.asr.import_file(os.path.join(SOURCE, "data/asr-ros/recordings/breakfast_merge.sqlite"))
        self.assertEqual(sorted(r["skipped"]), ["scene_a", "scene_b"])  # the demo data has them
        r = self.asr.import_file(os.path.join(SOURCE, "data/asr-ros/worlds/scene_a_correct.xml"), environment="py_world",
                                 idempotency_key="py-import-1")
        again = self.asr.import_file(os.path.join(SOURCE, "data/asr-ros/worlds/scene_a_correct.xml"),
                                     environment="py_world", idempotency_key="py-import-1")
        self.assertEqual(r, again)
        self.assertIn("py_world", [e["name"] for e in self.asr.list_environments()])

    def test_a_session_streamed_to_its_outcome(self):
        s = self.asr.create_session(SESSION)
        self.asr.run_session(s["id"])
        events = list(self.asr.iter_events(s["id"]))
        self.assertEqual([e["id"] for e in events], list(range(1, len(events) + 1)))  # none lost, none twice
        self.assertEqual([e["kind"] for e in events].count("outcome"), 1)
        self.assertEqual(events[-1]["to_state"], "FINISHED")
        done = self.asr.wait_session(s["id"])
        self.assertEqual(done["outcome"], "found_all_required_scenes")
        self.assertEqual(done["steps"], sum(e["kind"] == "transition" for e in events))


def self_client():
    return Client()


class CliTest(unittest.TestCase):
    def test_session_create_and_watch(self):
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(SESSION, f)
        code, out, err = asrctl("session", "create", f.name)
        self.assertEqual(code, 0, err)
        sid = out.strip()
        code, out, err = asrctl("--json", "session", "run", sid, "--watch")
        self.assertEqual(code, 0, err)
        self.assertEqual(json.loads(out)["outcome"], "found_all_required_scenes")
        code, out, _ = asrctl("session", "show", sid)
        self.assertIn("found_all_required_scenes", out)

    def test_exit_codes(self):
        code, _, err = asrctl("learn", "no_such_category")
        self.assertEqual(code, 1)
        self.assertIn("404", err)
        self.assertEqual(asrctl("frobnicate")[0], 2)
        self.assertEqual(asrctl("import", "x", "--offset", "1,2")[0], 2)
        self.assertEqual(asrctl("--help")[0], 0)
        code, out, _ = asrctl("--json", "session", "cancel", "s-nope")
        self.assertEqual(code, 1)
        self.assertEqual(json.loads(out)["status"], 404)

    def test_lists_and_options_after_the_command(self):
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(SESSION, f)
        sid = asrctl("session", "create", f.name)[1].strip()
        server = os.environ["ASR_SERVER"]
        alone = dict(os.environ, ASR_SERVER="http://127.0.0.1:9")  # nothing listens there
        r = subprocess.run(ASRCTL + ["session", "show", sid, "--server", server, "--json"], capture_output=True,
                           text=True, timeout=60, env=alone)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(json.loads(r.stdout)["id"], sid)
        code, out, err = asrctl("session", "list")
        self.assertEqual(code, 0, err)
        first = out.splitlines()[0]
        self.assertTrue(first.startswith(sid), first)  # newest first
        self.assertIn("story_1_all_in_schrank", first)
        listed = json.loads(asrctl("session", "list", "--json")[1])
        self.assertEqual(listed[0]["id"], sid)
        self.assertEqual(listed[0]["environment"], "story_1_all_in_schrank")
        self.assertEqual(len(listed), len(self_client().list_sessions()))
        code, out, _ = asrctl("categories")
        self.assertEqual(code, 0)
        self.assertIn("Gedeck_Schrank_2", out)
        code, out, _ = asrctl("environments")
        self.assertRegex(out, r"story_1_all_in_schrank +9 objects, map 500x500")
        self.assertEqual(asrctl("session", "show")[0], 2)  # the id is missing

    def test_cancel_of_an_ended_session_cancels_nothing(self):
        s = self_client().create_session(SESSION)
        self_client().run_session(s["id"])
        self_client().wait_session(s["id"])
        code, out, _ = asrctl("session", "cancel", s["id"])
        self.assertEqual(code, 1)
        self.assertIn("had ended already (found_all_required_scenes)", out)
        self.assertNotIn("None", out)
        self.assertEqual(self_client().get_session(s["id"])["outcome"], "found_all_required_scenes")

    def test_a_reader_that_stops_reading_gets_no_traceback(self):
        self_client().create_session(SESSION)
        p = subprocess.Popen(ASRCTL + ["session", "list"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        p.stdout.close()  # like `| head` that has had enough
        err = p.stderr.read()
        p.stderr.close()
        p.wait(timeout=60)
        self.assertNotIn("Traceback", err)
        self.assertNotIn("BrokenPipe", err)

    def test_example_script(self):
        r = subprocess.run([sys.executable, os.path.join(HERE, "..", "examples", "sim_session.py")],
                           capture_output=True, text=True, timeout=600)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("found_all_required_scenes", r.stdout)


if __name__ == "__main__":
    unittest.main()
