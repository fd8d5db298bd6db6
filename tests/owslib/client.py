"""OWSLib's OGC API - Processes client against a running tilth server.

Usage: python client.py http://127.0.0.1:PORT/api/v1/
Exits non-zero (with a message) on the first mismatch.
"""
import json
import sys
import time
import urllib.request
from urllib.parse import urljoin

from owslib.ogcapi.processes import Processes

base = sys.argv[1]
server_root = base.split("/api/v1")[0]
api = Processes(base)

conf = api.conformance()["conformsTo"]
prefix = "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/"
for c in ("core", "ogc-process-description", "json", "job-list", "dismiss"):
    assert prefix + c in conf, (c, conf)

ids = [p["id"] for p in api.processes()]
assert ids == ["simulate", "study", "wheel-curve", "field-plan"], ids

described = api.process("simulate")
assert described["id"] == "simulate"
assert "sync-execute" in described["jobControlOptions"]
assert "$defs" in described["inputs"]["scenario"]["schema"], described["inputs"]["scenario"]

inputs = {
    "scenario": {"robot": "awd", "soil": "sandy_loam", "implement": {"set_depth_m": 0.05},
                 "cycle": {"speed_kmh": 8, "distance_m": 5}},
    "p_gain": 10,
}

# Synchronous: the results document.
results = api.execute("simulate", inputs=inputs, response="document", async_=False)
assert isinstance(results["result"]["outcome"]["success"], bool), results
assert api.response_headers["Preference-Applied"] == "respond-sync"

# Asynchronous: a job; follow its Location.
inputs["scenario"]["cycle"]["distance_m"] = 6
status = api.execute("simulate", inputs=inputs, response="document", async_=True)
assert status["status"] in ("accepted", "running", "successful"), status
assert api.response_headers["Preference-Applied"] == "respond-async"
location = urljoin(server_root, api.response_headers["Location"])
deadline = time.time() + 60
while True:
    with urllib.request.urlopen(location) as r:
        info = json.load(r)
    if info["status"] in ("successful", "failed", "dismissed"):
        break
    assert time.time() < deadline, info
    time.sleep(0.05)
assert info["status"] == "successful", info
results_link = [l for l in info["links"] if l["rel"] == "http://www.opengis.net/def/rel/ogc/1.0/results"][0]
with urllib.request.urlopen(urljoin(server_root, results_link["href"])) as r:
    async_results = json.load(r)
assert async_results["result"]["outcome"]["success"] is True, async_results
assert async_results["result"]["provenance"]["request_hash"].startswith("sha256:"), async_results
print("owslib: conformance, processes, describe, execute sync and async: ok")
