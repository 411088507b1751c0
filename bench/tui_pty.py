"""The real `episodic teach` in a pseudo-terminal of 220×60: idle CPU, frames and bytes sent.

The baseline is the terminal itself: every figure is taken from what the process writes to a
real pty (the bytes a terminal would have to draw) and from the CPU time the kernel charges it
(/proc/PID/stat, all threads), so the compositor, Textual's diffing and the terminal output are
all inside the measurement, not just one widget. The bench answers Textual's query for
synchronized output (mode 2026) as tmux and modern terminals do, so each frame arrives between
`ESC[?2026h` and `ESC[?2026l` and can be counted.

    tui_idle_cpu          share of one core the teach screen uses while nobody touches it
                          (10 s, after it has drawn; target <= 0.05)
    tui_idle_bytes_per_s  bytes written to the terminal per second meanwhile
    tui_fps_220x60        frames per second that repaint the cell view (they carry its half
                          blocks, ▀; the view sends only the cells whose pixels changed, so
                          each such frame is a new picture of the moving arm) while the left
                          arm is jogged back and forth at the maximum jog speed (a held arrow
                          key: ~30 presses/s; target >= 29)
    tui_frames_per_s      every frame sent meanwhile (the status bar and readout too)
    tui_bytes_per_frame   bytes per frame meanwhile (printed: the terminal's share of the work)
    tui_jog_cpu           share of one core the app uses meanwhile (printed: what the frames
                          cost; the view is drawn after every sim pump, 50 a second, and
                          repaints only the cells that changed)

    python bench/tui_pty.py [--idle S] [--jog S] [--quick]
"""

from __future__ import annotations

import argparse
import fcntl
import os
import pty
import select
import struct
import subprocess
import sys
import tempfile
import termios
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COLS, ROWS = 220, 60
QUERY, SUPPORTED = b"\x1b[?2026$p", b"\x1b[?2026;2$y"
FRAME_END = b"\x1b[?2026l"
RIGHT, LEFT = b"\x1b[C", b"\x1b[D"
HALF_BLOCK = "▀".encode()  # the cell view draws with it; no other panel does


class Terminal:
    """A pty the size of a wide terminal, with `episodic teach` on its other end."""

    def __init__(self, library: Path) -> None:
        master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", ROWS, COLS, 0, 0))
        env = {k: v for k, v in os.environ.items()
               if not k.startswith(("EPISODIC_", "NO_COLOR", "COLUMNS", "LINES"))}
        env.update(TERM="xterm-256color", COLUMNS=str(COLS), LINES=str(ROWS))
        env.pop("PYTHONDONTWRITEBYTECODE", None)  # an installed package has its .pyc files
        script = Path(sys.executable).with_name("episodic")
        self.proc = subprocess.Popen(
            [str(script), "teach", "cells/machine_tending.yaml", "--app", "benchpty",
             "--library", str(library)],
            cwd=ROOT, env=env, stdin=slave, stdout=slave, stderr=slave, start_new_session=True)
        os.close(slave)
        self.fd = master
        self.out = bytearray()

    def pump(self, seconds: float) -> bytes:
        """Read what the app writes for `seconds`, answering its terminal queries."""
        got = bytearray()
        end = time.perf_counter() + seconds
        while (left := end - time.perf_counter()) > 0 and self.proc.poll() is None:
            ready, _, _ = select.select([self.fd], [], [], min(left, 0.05))
            if ready:
                try:
                    chunk = os.read(self.fd, 1 << 16)
                except OSError:
                    break
                if QUERY in chunk:
                    os.write(self.fd, SUPPORTED)
                got += chunk
        self.out += got
        return bytes(got)

    def until(self, text: bytes, seconds: float) -> None:
        end = time.perf_counter() + seconds
        while text not in self.out:
            if time.perf_counter() > end or self.proc.poll() is not None:
                raise SystemExit(f"the teach screen did not show {text!r} "
                                 f"(exit {self.proc.poll()}): {bytes(self.out[-500:])!r}")
            self.pump(0.1)

    def cpu_s(self) -> float:
        """User + system CPU seconds of the app so far (every thread)."""
        fields = Path(f"/proc/{self.proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def close(self) -> None:
        try:
            os.write(self.fd, b"\x11")  # ctrl+q
            self.pump(3.0)
        except OSError:
            pass
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)
        os.close(self.fd)


def idle(term: Terminal, seconds: float) -> tuple[float, float]:
    cpu0, t0 = term.cpu_s(), time.perf_counter()
    sent = term.pump(seconds)
    wall = time.perf_counter() - t0
    return (term.cpu_s() - cpu0) / wall, len(sent) / wall


def jog(term: Terminal, seconds: float) -> tuple[float, float, float, float]:
    os.write(term.fd, b"3")  # the maximum jog speed
    term.pump(0.3)
    frames = view_frames = bytes_ = 0
    cpu0 = term.cpu_s()
    pending = b""
    t0 = time.perf_counter()
    k = 0
    while time.perf_counter() - t0 < seconds:
        os.write(term.fd, RIGHT if (k // 12) % 2 == 0 else LEFT)
        k += 1
        chunk = term.pump(1 / 30)
        bytes_ += len(chunk)
        *done, pending = (pending + chunk).split(FRAME_END)
        frames += len(done)
        view_frames += sum(1 for frame in done if HALF_BLOCK in frame)
    wall = time.perf_counter() - t0
    cpu = (term.cpu_s() - cpu0) / wall
    return view_frames / wall, frames / wall, bytes_ / max(1, frames), cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--idle", type=float, default=10.0, help="seconds untouched")
    ap.add_argument("--jog", type=float, default=5.0, help="seconds of jogging")
    ap.add_argument("--quick", action="store_true", help="2 s of each (CI: the bench runs)")
    args = ap.parse_args()
    if args.quick:
        args.idle = args.jog = 2.0
    with tempfile.TemporaryDirectory(prefix="bench-pty-") as tmp:
        term = Terminal(Path(tmp) / "library")
        try:
            term.until(b"TEACH", 60.0)
            term.pump(1.5)  # the first frames and the timers settle
            cpu, idle_rate = idle(term, args.idle)
            fps, all_fps, per_frame, jog_cpu = jog(term, args.jog)
        finally:
            term.close()
    print(f"{COLS}x{ROWS} pty; idle {args.idle:g} s, jog {args.jog:g} s")
    print(f"tui_idle_cpu: {cpu:.3f}")
    print(f"tui_idle_bytes_per_s: {idle_rate:.0f}")
    print(f"tui_fps_220x60: {fps:.1f}")
    print(f"tui_frames_per_s: {all_fps:.1f}")
    print(f"tui_bytes_per_frame: {per_frame:.0f}")
    print(f"tui_jog_cpu: {jog_cpu:.3f}")


if __name__ == "__main__":
    main()
