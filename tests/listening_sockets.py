"""The listening sockets of a process tree, read from /proc (no `ss`/`netstat` needed).

A socket is "listening" here when it can be reached from outside the process: a TCP socket in
state LISTEN, or an unconnected UDP socket (any bound UDP socket receives datagrams). Each is
matched to its process through the socket inodes of /proc/<pid>/fd, and read from that
process's own network namespace (/proc/<pid>/net/tcp, tcp6, udp, udp6).

    python tests/listening_sockets.py <pid>      # the tree under <pid>, one socket a line

Used by tests/test_bind_address.py.
"""
from __future__ import annotations

import dataclasses
import ipaddress
import os
import sys
from typing import Dict, Iterable, List, Set

TCP_LISTEN = "0A"
UDP_UNCONNECTED = "07"


@dataclasses.dataclass(frozen=True)
class ListeningSocket:
    """One listening socket of one process."""

    pid: int
    command: str
    protocol: str      # tcp, tcp6, udp, udp6
    address: str       # the bound local address, e.g. 127.0.0.1 or ::
    port: int

    @property
    def loopback(self) -> bool:
        """Bound to a loopback address only (127.0.0.0/8, ::1, or ::ffff:127.x)."""
        addr = ipaddress.ip_address(self.address)
        if isinstance(addr, ipaddress.IPv6Address) and addr.ipv4_mapped is not None:
            addr = addr.ipv4_mapped
        return addr.is_loopback

    def __str__(self) -> str:
        host = f"[{self.address}]" if ":" in self.address else self.address
        return f"{self.protocol:4} {host}:{self.port:<6} pid {self.pid} {self.command}"


def descendants(root: int) -> List[int]:
    """``root`` and every process below it (children of children ...), from /proc/<pid>/stat."""
    parent: Dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", "r") as fh:
                stat = fh.read()
        except OSError:
            continue   # the process ended meanwhile
        # "pid (comm) state ppid ...": comm may hold spaces and parentheses; split after the last ")".
        fields = stat.rsplit(")", 1)[1].split()
        parent[int(entry)] = int(fields[1])
    tree, frontier = [root], [root]
    while frontier:
        frontier = [pid for pid, ppid in parent.items() if ppid in frontier and pid not in tree]
        tree.extend(frontier)
    return tree


def _socket_inodes(pid: int) -> Set[str]:
    inodes = set()
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except OSError:
        return inodes
    for fd in fds:
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[len("socket:["):-1])
    return inodes


def _decode_address(hex_addr: str) -> str:
    """/proc/net's address: 32-bit words in host (little-endian) byte order."""
    raw = bytes.fromhex(hex_addr)
    words = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
    return str(ipaddress.ip_address(words))


def _table(pid: int, protocol: str) -> Iterable[tuple]:
    """(inode, address, port, state, remote port) rows of /proc/<pid>/net/<protocol>."""
    try:
        with open(f"/proc/{pid}/net/{protocol}", "r") as fh:
            lines = fh.readlines()[1:]
    except OSError:
        return []
    rows = []
    for line in lines:
        fields = line.split()
        local, remote, state, inode = fields[1], fields[2], fields[3], fields[9]
        host, port = local.split(":")
        rows.append((inode, _decode_address(host), int(port, 16), state, int(remote.split(":")[1], 16)))
    return rows


def _command(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            argv = fh.read().split(b"\0")
    except OSError:
        return "?"
    words = [a.decode(errors="replace") for a in argv if a]
    return " ".join(words)[:160]


def listening_sockets(pids: Iterable[int]) -> List[ListeningSocket]:
    """Every listening TCP socket and unconnected UDP socket held by the processes ``pids``."""
    found = []
    for pid in pids:
        inodes = _socket_inodes(pid)
        if not inodes:
            continue
        command = _command(pid)
        for protocol in ("tcp", "tcp6", "udp", "udp6"):
            for inode, address, port, state, remote_port in _table(pid, protocol):
                if inode not in inodes:
                    continue
                listening = (state == TCP_LISTEN) if protocol.startswith("tcp") else (
                    state == UDP_UNCONNECTED and remote_port == 0)
                if listening:
                    found.append(ListeningSocket(pid, command, protocol, address, port))
    return found


def main(argv: List[str]) -> int:
    """Print the listening sockets of the tree under each pid given."""
    if len(argv) < 2:
        print(__doc__)
        return 2
    for root in argv[1:]:
        for sock in listening_sockets(descendants(int(root))):
            print(("loopback " if sock.loopback else "OPEN     ") + str(sock))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
