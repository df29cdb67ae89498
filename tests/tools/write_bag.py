#!/usr/bin/python3
"""Writes the samples of a simucal rate imu.csv as sensor_msgs/Imu messages
into a ROS bag, for tests/tools/import_bag_test.cc.

ROS 1: Debian's own rosbag and sensor_msgs (python3-rosbag,
python3-sensor-msgs). ROS 2: the rosbag2 sqlite3 schema written with
Python's sqlite3, the messages CDR-serialised here with struct (an encoder
independent of simucal's decoder).

Header stamps are the CSV's t read as exact decimals (integer nanoseconds)
plus --offset_s; receive times lag them by 2 ms plus a small deterministic
jitter. --reorder K / --duplicate K spoil the stamps of messages K and K+1
(1-based), receive times untouched. --other_frame K: every K-th message
(1-based) has header.frame_id 'imu_1' instead of 'imu_0', as when two IMUs
publish on one topic.

usage: write_bag.py --csv imu.csv --out FILE|DIR --format ros1|ros2
       [--topic /imu] [--offset_s 1700000000] [--cdr le|be|xcdr2] [--compression lz4]
       [--metadata] [--reorder K] [--duplicate K] [--other_frame K]
"""
import argparse
import os
import sqlite3
import struct

NS = 1000000000


def stamp_ns(text):
    """Exact integer nanoseconds of a non-negative decimal like '12.345000'."""
    whole, _, frac = text.partition(".")
    return int(whole) * NS + int((frac + "000000000")[:9])


def read_csv(path):
    rows = []
    with open(path) as f:
        header = None
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            fields = line.split(",")
            if header is None:
                header = fields
                assert header[:7] == ["t", "gx", "gy", "gz", "ax", "ay", "az"], header
                continue
            rows.append((stamp_ns(fields[0]), [float(x) for x in fields[1:7]]))
    return rows


def messages(args):
    rows = read_csv(args.csv)
    out = []
    for i, (t, v) in enumerate(rows):
        stamp = t + args.offset_s * NS
        receive = stamp + 2000000 + (i * 7919 % 13) * 10000  # 2 ms + 0..0.12 ms
        out.append([stamp, receive, v])
    for k, swap in ((args.reorder, True), (args.duplicate, False)):
        if k:
            a, b = out[k - 1], out[k]
            if swap:
                a[0], b[0] = b[0], a[0]
            else:
                b[0] = a[0]
    return out


def frame(args, i):
    """header.frame_id of message i (0-based)."""
    return "imu_1" if args.other_frame and (i + 1) % args.other_frame == 0 else "imu_0"


def write_ros1(args, msgs):
    import genpy
    import rosbag
    from sensor_msgs.msg import Imu
    from std_msgs.msg import String

    def time(ns):
        return genpy.Time(ns // NS, ns % NS)

    with rosbag.Bag(args.out, "w", compression=args.compression) as bag:
        for i, (stamp, receive, v) in enumerate(msgs):
            m = Imu()
            m.header.seq = i
            m.header.stamp = time(stamp)
            m.header.frame_id = frame(args, i)
            m.orientation_covariance[0] = -1.0  # no orientation
            (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z,
             m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z) = v
            bag.write(args.topic, m, t=time(receive))
            if i % 500 == 0:
                bag.write("/status", String(data="recording"), t=time(receive))


class Cdr:
    def __init__(self, kind):
        self.e = ">" if kind == "be" else "<"
        self.max_align = 4 if kind == "xcdr2" else 8
        ident = {"be": 0, "le": 1, "xcdr2": 7}[kind]
        self.head = bytes([0, ident, 0, 0])
        self.b = bytearray()

    def align(self, n):
        n = min(n, self.max_align)
        self.b += b"\0" * (-len(self.b) % n)

    def u32(self, x, fmt="I"):
        self.align(4)
        self.b += struct.pack(self.e + fmt, x)

    def f64(self, x):
        self.align(8)
        self.b += struct.pack(self.e + "d", x)

    def string(self, s):
        data = s.encode() + b"\0"
        self.u32(len(data))
        self.b += data

    def bytes(self):
        return self.head + bytes(self.b)


def imu_cdr(kind, stamp, v, frame_id="imu_0"):
    """frame_id 'imu_0' (6 bytes with its NUL) ends at 18 from the header's
    end: the first float64 starts at 24 in XCDR1, at 20 in XCDR2."""
    c = Cdr(kind)
    c.u32(stamp // NS, "i")
    c.u32(stamp % NS)
    c.string(frame_id)
    for x in [0.0, 0.0, 0.0, 1.0] + [-1.0] + [0.0] * 8:  # orientation (none) and its covariance
        c.f64(x)
    for x in v[0:3] + [0.0] * 9 + v[3:6] + [0.0] * 9:
        c.f64(x)
    return c.bytes()


def write_ros2(args, msgs):
    if args.metadata:
        os.makedirs(args.out)
        db_path = os.path.join(args.out, "bag_0.db3")
    else:
        db_path = args.out
    db = sqlite3.connect(db_path)
    db.executescript("""
        CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
        INSERT INTO schema VALUES (3, 'humble');
        CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                            serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
        CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                              timestamp INTEGER NOT NULL, data BLOB NOT NULL);
        CREATE INDEX timestamp_idx ON messages (timestamp ASC);
    """)
    db.execute("INSERT INTO topics VALUES (1, '/status', 'std_msgs/msg/String', 'cdr', '')")
    db.execute("INSERT INTO topics VALUES (2, ?, 'sensor_msgs/msg/Imu', 'cdr', '')", (args.topic,))
    rows = []
    for i, (stamp, receive, v) in enumerate(msgs):
        rows.append((2, receive, imu_cdr(args.cdr, stamp, v, frame(args, i))))
        if i % 500 == 0:
            rows.append((1, receive, bytes([0, 1, 0, 0, 10, 0, 0, 0]) + b"recording\0"))
    db.executemany("INSERT INTO messages(topic_id, timestamp, data) VALUES (?, ?, ?)", rows)
    db.commit()
    db.close()
    if args.metadata:
        with open(os.path.join(args.out, "metadata.yaml"), "w") as f:
            f.write("rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n"
                    "  relative_file_paths:\n    - bag_0.db3\n  message_count: %d\n"
                    "  compression_format: \"\"\n  compression_mode: \"\"\n" % len(rows))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--csv", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--format", choices=["ros1", "ros2"], required=True)
    p.add_argument("--topic", default="/imu")
    p.add_argument("--offset_s", type=int, default=1700000000)
    p.add_argument("--cdr", choices=["le", "be", "xcdr2"], default="le")
    p.add_argument("--compression", choices=["none", "bz2", "lz4"], default="none", help="ROS 1 chunks")
    p.add_argument("--metadata", action="store_true", help="ROS 2: a bag folder with metadata.yaml")
    p.add_argument("--reorder", type=int, default=0)
    p.add_argument("--duplicate", type=int, default=0)
    p.add_argument("--other_frame", type=int, default=0)
    args = p.parse_args()
    msgs = messages(args)
    (write_ros1 if args.format == "ros1" else write_ros2)(args, msgs)


if __name__ == "__main__":
    main()
