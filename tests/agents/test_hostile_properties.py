"""Property-based tests (hypothesis) of the agents' readers: any bytes, any JSON, any name.

Whatever a run record, a model's pickled class reference or an output name holds, the readers answer
with a value or a ValueError (a warning for a record): never another exception, never a record taken
as whole when it is not, never a path outside its folder.
"""

from __future__ import annotations

import base64
import json
import warnings
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st
from selfdisc_gym.agents import storage
from selfdisc_gym.agents.evaluation.records import RESUME_KEYS, load_record, problem
from selfdisc_gym.agents.policies.model_file import class_reference

EXPECT = {"key": "paper-1__s0__naive", "scene": "paper-1", "seed": 0, "policy": "naive", "policy_spec": "naive"}
EXPECT |= {"policy_digest": None, "steps_requested": 30}
json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=20,
)


@settings(max_examples=200, deadline=None)
@given(value=json_values, with_keys=st.booleans())
def test_any_json_is_either_a_whole_record_or_named_broken(value: object, with_keys: bool) -> None:
    if with_keys and isinstance(value, dict):
        value = {**value, **EXPECT}
    why = problem(value, EXPECT)
    assert why is None or (isinstance(why, str) and why)
    assert why is not None  # random JSON is never a whole record


@settings(max_examples=100, deadline=None)
@given(raw=st.binary(max_size=400))
def test_any_bytes_as_a_record_warn_or_are_skipped(raw: bytes) -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        record = Path(tmp) / "r.json"
        record.write_bytes(raw)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            assert load_record(str(record), EXPECT, need_frames=True) is None


@settings(max_examples=200, deadline=None)
@given(raw=st.binary(max_size=200))
def test_any_pickle_bytes_are_a_class_name_or_refused(raw: bytes) -> None:
    entry = {":serialized:": base64.b64encode(raw).decode()}
    try:
        ref = class_reference(entry, "policy_class")
    except ValueError:
        return
    assert isinstance(ref, tuple) and len(ref) == 2


@settings(max_examples=200, deadline=None)
@given(name=st.text(alphabet="ab./\\~ ", max_size=12))
def test_any_name_stays_inside_or_is_refused(name: str) -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "out"
        try:
            path = storage.inside(base, name, "--report-name")
        except ValueError:
            return
        assert base.resolve() in path.resolve().parents


def test_resume_keys_are_json() -> None:
    assert json.loads(json.dumps(EXPECT)) == EXPECT and set(EXPECT) == set(RESUME_KEYS)
