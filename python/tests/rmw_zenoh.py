"""A ROS 2 client of inhand's interface written from rmw_zenoh's design document
(ros2/rmw_zenoh `docs/design.md`) and REP 2011, not from the bridge's code: the RIHS01
type hashes of `ros/inhand_msgs` computed from the interface files, the messages as
pycdr2 structures, the key expressions and the attachment. Used by `test_ros2.py` and
by `inhand bench`'s zenoh-ros2 row (`benches/python/ros2_bench.py`).
"""

import hashlib
import json
import struct
import time
from dataclasses import dataclass
from pathlib import Path

from pycdr2 import IdlStruct
from pycdr2.types import float64, sequence, uint8, uint64

REPO = Path(__file__).resolve().parents[2]
MSGS = REPO / "ros" / "inhand_msgs"

# --- REP 2011 type descriptions and RIHS01 hashes -----------------------------------

BASIC = {"int8": 2, "uint8": 3, "char": 3, "int16": 4, "uint16": 5, "int32": 6, "uint32": 7, "int64": 8,
         "uint64": 9, "float32": 10, "float64": 11, "bool": 15, "byte": 16, "string": 17}


def field(name, type_id, capacity=0, nested=""):
    return {"name": name, "type": {"type_id": type_id, "capacity": capacity, "string_capacity": 0,
                                   "nested_type_name": nested}}


def parse_fields(text: str, package: str) -> list[dict]:
    out = []
    for line in text.splitlines():
        line = line.split("#")[0].strip()
        if not line or "=" in line:
            continue
        ty, name = line.split()[:2]
        base, _, suffix = ty.partition("[")
        if base in BASIC:
            type_id, nested = BASIC[base], ""
        else:
            pkg, _, msg = base.rpartition("/")
            type_id, nested = 1, f"{pkg or package}/msg/{msg}"
        capacity = 0
        if suffix == "]":
            type_id += 144  # unbounded sequence
        elif suffix.startswith("<="):
            type_id, capacity = type_id + 96, int(suffix[2:-1])
        elif suffix:
            type_id, capacity = type_id + 48, int(suffix[:-1])
        out.append(field(name, type_id, capacity, nested))
    return out


def add(types: dict, type_name: str, text: str) -> None:
    package = type_name.split("/")[0]
    if "/srv/" not in type_name:
        types[type_name] = {"type_name": type_name, "fields": parse_fields(text, package)}
        return
    request, response = text.split("\n---", 1)
    req, resp, event = (f"{type_name}_{p}" for p in ("Request", "Response", "Event"))
    types[req] = {"type_name": req, "fields": parse_fields(request, package)}
    types[resp] = {"type_name": resp, "fields": parse_fields(response, package)}
    # rosidl's generated event message: the info, then up to one request and one response.
    types[event] = {"type_name": event, "fields": [
        field("info", 1, 0, "service_msgs/msg/ServiceEventInfo"), field("request", 97, 1, req),
        field("response", 97, 1, resp)]}
    types[type_name] = {"type_name": type_name, "fields": [
        field("request_message", 1, 0, req), field("response_message", 1, 0, resp),
        field("event_message", 1, 0, event)]}


def rihs01(type_name: str, types: dict) -> str:
    seen, queue = set(), [f["type"]["nested_type_name"] for f in types[type_name]["fields"]]
    while queue:
        t = queue.pop()
        if t and t not in seen:
            seen.add(t)
            queue += [f["type"]["nested_type_name"] for f in types[t]["fields"]]
    doc = {"type_description": types[type_name], "referenced_type_descriptions": [types[t] for t in sorted(seen)]}
    return "RIHS01_" + hashlib.sha256(json.dumps(doc, separators=(", ", ": ")).encode()).hexdigest()


def base_types() -> dict:
    types: dict = {}
    add(types, "builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n")
    add(types, "service_msgs/msg/ServiceEventInfo",
        "uint8 event_type\nbuiltin_interfaces/Time stamp\nchar[16] client_gid\nint64 sequence_number\n")
    return types


def inhand_types() -> dict:
    types = base_types()
    for kind in ("msg", "srv"):
        for path in sorted((MSGS / kind).glob(f"*.{kind}")):
            add(types, f"inhand_msgs/{kind}/{path.stem}", path.read_text())
    return types


# --- The messages, as pycdr2 structures written from the interface files ------------

@dataclass
class StepActions(IdlStruct, typename="inhand_msgs/msg/StepActions"):
    actions: sequence[str]


@dataclass
class GraspSequence(IdlStruct, typename="inhand_msgs/msg/GraspSequence"):
    grasps: sequence[uint8]
    probability: float64
    step_probabilities: sequence[float64]
    step_actions: sequence[StepActions]
    poses: sequence[str]


@dataclass
class GraspCandidate(IdlStruct, typename="inhand_msgs/msg/GraspCandidate"):
    grasp: uint8
    has_quality: bool
    quality: float64
    id: uint64


@dataclass
class RankedGrasp(IdlStruct, typename="inhand_msgs/msg/RankedGrasp"):
    candidate: GraspCandidate
    selected: bool
    relevance: float64
    score: float64
    plan: GraspSequence


@dataclass
class Outcome(IdlStruct, typename="inhand_msgs/msg/Outcome"):
    object: str
    start: uint8
    end: uint8
    success: bool
    actions: sequence[str]
    start_pose: str = ""
    end_pose: str = ""


@dataclass
class ModelUpdate(IdlStruct, typename="inhand_msgs/msg/ModelUpdate"):
    generation: uint64
    model_fingerprint: str
    changed_objects: sequence[str]


@dataclass
class PlanRequest(IdlStruct, typename="inhand_msgs/srv/PlanGraspSequence_Request"):
    object: str
    diameter_mm: float64
    length_mm: float64
    start: str
    task: str
    exclude_from: sequence[uint8]
    exclude_to: sequence[uint8]
    avoid: sequence[uint8]
    alternatives: uint8
    horizon: uint8
    policy: str


@dataclass
class PlanResponse(IdlStruct, typename="inhand_msgs/srv/PlanGraspSequence_Response"):
    sequences: sequence[GraspSequence]
    generation: uint64
    error: str


@dataclass
class RankRequest(IdlStruct, typename="inhand_msgs/srv/RankInitialGrasps_Request"):
    object: str
    diameter_mm: float64
    length_mm: float64
    task: str
    candidates: sequence[GraspCandidate]
    method: str
    parameter: float64


@dataclass
class RankResponse(IdlStruct, typename="inhand_msgs/srv/RankInitialGrasps_Response"):
    ranked: sequence[RankedGrasp]
    generation: uint64
    error: str


@dataclass
class ClassifyRequest(IdlStruct, typename="inhand_msgs/srv/ClassifyObject_Request"):
    diameter_mm: float64
    length_mm: float64


@dataclass
class ClassifyResponse(IdlStruct, typename="inhand_msgs/srv/ClassifyObject_Response"):
    object: str
    object_class: str
    posterior: sequence[float64]
    classes: sequence[str]
    generation: uint64
    error: str


def plan_request(obj="", start="", task="", **kw) -> PlanRequest:
    fields = dict(object=obj, diameter_mm=0.0, length_mm=0.0, start=start, task=task, exclude_from=[],
                  exclude_to=[], avoid=[], alternatives=0, horizon=0, policy="")
    fields.update(kw)
    return PlanRequest(**fields)


# --- rmw_zenoh's mapping ------------------------------------------------------------

def dds(type_name: str) -> str:
    pkg, kind, name = type_name.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


def key(domain: int, fqn: str, type_name: str, types: dict) -> str:
    return f"{domain}/{fqn.strip('/')}/{dds(type_name)}/{rihs01(type_name, types)}"


def attachment(sequence_number: int, gid: bytes) -> bytes:
    return struct.pack("<qqB", sequence_number, time.time_ns(), 16) + gid


