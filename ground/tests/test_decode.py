"""The decoder against captures the real sim-host wrote (loopback link, f64 wire)."""

from __future__ import annotations

import csv
import re
import socket
import threading
from pathlib import Path

import pytest

from dsr_ground import FrameDecoder, encode_frame, read_capture
from dsr_ground.capture import CaptureError
from dsr_ground.cli import main


def same_frames(a, b):
    """Frames equal field by field, a NaN equal to a NaN (an Event before the first step
    carries t = NaN)."""

    def key(f):
        vals = {k: ("nan" if isinstance(v, float) and v != v else v) for k, v in f.values.items()}
        return (f.version, f.type, f.name, f.seq, f.seq_check, vals)

    return len(a) == len(b) and all(key(x) == key(y) for x, y in zip(a, b))
from dsr_ground.live import run, tcp_source
from dsr_ground.records import DictionaryMismatch, check_dictionary, decode_capture

STEPS = 1601  # 1.6 s at 1 kHz, both ends included: the motors start at 1.5 s


def test_hash_is_the_crc_the_rust_side_computes(dictionary, clean_capture):
    decoded = decode_capture(dictionary, read_capture(clean_capture[0]))
    hellos = [r.frame for r in decoded.frames if r.frame.name in ("Hello", "HelloAck")]
    assert [h.name for h in hellos] == ["Hello", "HelloAck"]
    # Both peers carry hil_protocol::DICTIONARY_HASH: the CRC-32C of the same bytes.
    assert {h.values["dictionary"] for h in hellos} == {dictionary.hash}


def test_every_frame_of_a_clean_run_decodes(dictionary, clean_capture):
    cap = read_capture(clean_capture[0])
    assert cap.protocol_version == dictionary.protocol_version and not cap.truncated
    decoded = decode_capture(dictionary, cap)
    assert decoded.errors == []
    names = [r.frame.name for r in decoded.frames]
    # One sensor frame and one answer per step, telemetry every step on loopback, the
    # node's settings and the 155 controller keys in batches of 16, one commit.
    assert names.count("SensorFrameF64") == STEPS
    assert names.count("ActuatorCommandF64") == STEPS
    assert names.count("Telemetry") == STEPS
    # The node's settings in one batch, then the controller's keys 16 to a batch.
    controller_keys = sum(1 for k in dictionary.config_keys if k < 0xF000)
    assert names.count("ConfigSetBatch") == 1 + -(-controller_keys // 16)
    assert names.count("ConfigCommit") == 1
    keys = {v for r in decoded.frames if r.frame.name == "ConfigSetBatch"
            for k, v in r.frame.values.items() if k.startswith("key[")}
    assert keys == set(dictionary.config_keys), "every key of the dictionary is uploaded"
    assert all(c.seq_gaps == 0 and c.seq_duplicates == 0 for c in decoded.counters)


def test_torques_are_the_trace_bit_for_bit(dictionary, clean_capture):
    cap, out = clean_capture
    decoded = decode_capture(dictionary, read_capture(cap))
    with open(out / "trace.csv", newline="") as f:
        trace = list(csv.DictReader(f))
    assert len(trace) == STEPS
    answers = {int(r.frame.values["k"]): r.frame.values for r in decoded.frames
               if r.frame.name == "ActuatorCommandF64"}
    sensors = {int(r.frame.values["k"]): r.frame.values for r in decoded.frames
               if r.frame.name == "SensorFrameF64"}
    for k, row in enumerate(trace):
        for i in range(7):
            assert float(row[f"tau{i}"]) == answers[k][f"tau[{i}]"], (k, i)
        assert int(row["stage"]) == answers[k]["stage"]
    driven = [k for k in answers if any(answers[k][f"tau[{i}]"] != 0.0 for i in range(7))]
    assert len(driven) > 90 and min(driven) >= 1500, "the torques compared include driven ones"
    # The plant state the host sent is the trace's (the state before the step).
    for k, row in enumerate(trace):
        assert float(row["x0"]) == sensors[k]["q[0]"] and float(row["th6"]) == sensors[k]["q[8]"]


def host_rx_counters(stdout: str) -> dict[str, int]:
    m = re.search(
        r"host rx: \d+ bytes, (\d+) frames ok, (\d+) rejected \(crc (\d+), cobs (\d+), "
        r"overlong (\d+), too short (\d+), length (\d+), type (\d+), bad length (\d+), "
        r"field (\d+), version (\d+)\), seq gaps (\d+), seq duplicates (\d+)",
        stdout,
    )
    assert m, stdout[-3000:]
    keys = ["frames_ok", "rejected", "crc_errors", "cobs_errors", "overlong", "too_short",
            "length_mismatch", "unknown_type", "bad_length", "invalid_field",
            "version_mismatch", "seq_gaps", "seq_duplicates"]
    return dict(zip(keys, map(int, m.groups())))


def test_corrupted_link_counters_match_the_hosts_decoder(dictionary, corrupt_capture):
    cap, out = corrupt_capture
    decoded = decode_capture(dictionary, read_capture(cap))
    c = decoded.counters[1].as_dict()
    c["rejected"] = decoded.counters[1].rejected()
    rust = host_rx_counters((cap.parent / "stdout.txt").read_text())
    assert c["rejected"] > 0, "the injection damaged frames"
    assert {k: c[k] for k in rust} == rust
    kinds = {e.kind for _, _, e in decoded.errors}
    assert kinds <= set(decoded.counters[1].REJECTIONS)


def test_cli_writes_csvs_and_prints(dictionary, clean_capture, tmp_path, capsys):
    cap, _ = clean_capture
    assert main(["--dictionary", str(REPO_DICT), "decode", str(cap), "--csv",
                 str(tmp_path / "csv"), "--print", "--every", "100"]) == 0
    printed = capsys.readouterr().out
    assert f"ActuatorCommandF64 {STEPS}" in printed and "step=1600" in printed
    with open(tmp_path / "csv" / "channels.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == STEPS
    assert [c["name"] for c in dictionary.channels] == list(rows[0].keys())
    assert int(rows[-1]["step"]) == STEPS - 1 and rows[-1]["fe"] != ""
    with open(tmp_path / "csv" / "Telemetry.csv", newline="") as f:
        assert len(list(csv.DictReader(f))) == STEPS
    assert not list((tmp_path / "csv").glob(".*.tmp")), "written whole"


def test_live_tcp_link_decodes_as_the_file(dictionary, clean_capture):
    stream = b"".join(r.data for r in read_capture(clean_capture[0]).records if r.direction == 1)
    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]

    def serve():
        conn, _ = server.accept()
        with conn:
            for i in range(0, len(stream), 1000):  # in pieces, frames split across reads
                conn.sendall(stream[i : i + 1000])

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    got = []
    dec = run(dictionary, tcp_source(f"127.0.0.1:{port}", 5.0), got.append,
              lambda e: pytest.fail(str(e)))
    t.join(5)
    server.close()
    want = [r.frame for r in decode_capture(dictionary, read_capture(clean_capture[0])).frames
            if r.direction == 1]
    assert same_frames([f.frame for f in got], want)
    assert dec.counters.frames_ok == len(want) and dec.counters.rejected() == 0


def test_another_dictionary_is_refused_naming_both(dictionary):
    foreign = dictionary.hash ^ 0x10
    wire = encode_frame(dictionary, "HelloAck", {"protocol_version": 2, "role": 2,
                                                 "dictionary": foreign})
    dec = FrameDecoder(dictionary)
    (frame,) = list(dec.push(b"\x00" + wire))
    with pytest.raises(DictionaryMismatch) as e:
        check_dictionary(dictionary, frame)
    assert f"{foreign:#010x}" in str(e.value) and f"{dictionary.hash:#010x}" in str(e.value)


def test_a_frame_is_judged_in_the_icds_order(dictionary):
    d = dictionary
    good = encode_frame(d, "ModeCommand", {"mode": 3}, seq=5)
    dec = FrameDecoder(d)
    (f,) = list(dec.push(good))
    assert (f.name, f.values["mode"], d.codes["commands"][f.values["mode"]]) == (
        "ModeCommand", 3, "SAFE")
    bad_mode = encode_frame(d, "ModeCommand", {"mode": 4})
    flipped = bytearray(good)
    flipped[3] ^= 0x01
    results = list(dec.push(bad_mode + bytes(flipped) + b"\x05\x11\x22\x00" + b"\x01" * 200 + b"\x00"))
    assert [getattr(r, "kind", None) for r in results] == [
        "invalid_field", "crc_errors", "cobs_errors", "overlong"]
    assert dec.counters.rejected() == 4 and dec.counters.frames_ok == 1


def test_a_truncated_or_foreign_file(tmp_path, clean_capture):
    data = Path(clean_capture[0]).read_bytes()
    cut = tmp_path / "cut.cap"
    cut.write_bytes(data[:-5])
    cap = read_capture(cut)
    assert cap.truncated and len(cap.records) > 0
    other = tmp_path / "other.cap"
    other.write_bytes(b"NOT-A-CAPTURE-FILE")
    with pytest.raises(CaptureError):
        read_capture(other)


def test_plot(dictionary, clean_capture, tmp_path):
    pytest.importorskip("matplotlib")
    png = tmp_path / "channels.png"
    assert main(["--dictionary", str(REPO_DICT), "decode", str(clean_capture[0]),
                 "--plot", str(png)]) == 0
    assert png.stat().st_size > 10_000


REPO_DICT = Path(__file__).resolve().parents[2] / "dictionary/dsr.toml"


def test_live_serial_link_decodes_as_the_file(dictionary, clean_capture):
    """The serial path through pyserial, on a pseudo-terminal (no hardware)."""
    pytest.importorskip("serial")
    import os
    import tty

    from dsr_ground.live import serial_source

    frames = decode_capture(dictionary, read_capture(clean_capture[0])).frames
    stream = b"".join(r.data for r in read_capture(clean_capture[0]).records if r.direction == 1)
    master, slave = os.openpty()
    tty.setraw(slave)
    name = os.ttyname(slave)

    def feed():
        for i in range(0, len(stream), 512):
            os.write(master, stream[i : i + 512])

    source = serial_source(name, 2_000_000, 2.0)  # open (and flushed) before the bytes come
    t = threading.Thread(target=feed, daemon=True)
    t.start()
    got = []
    want = [r.frame for r in frames if r.direction == 1]
    dec = run(dictionary, source, got.append, lambda e: pytest.fail(str(e)), max_frames=len(want))
    t.join(5)
    os.close(master)
    os.close(slave)
    assert same_frames([f.frame for f in got], want) and dec.counters.rejected() == 0
