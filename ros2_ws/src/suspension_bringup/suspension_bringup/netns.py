"""Two network namespaces joined by a veth pair: the controller's computer and the vehicle's, on one machine
(root only). Addresses come from the benchmarking range 198.18.0.0/15 and exist only inside the two
namespaces, which ``remove`` deletes again (with the pair). Used by test_multihost.py and the soak."""
from __future__ import annotations

import os
import shutil
import subprocess
from typing import NamedTuple


class Hosts(NamedTuple):
    host: str       # the vehicle's namespace: plant, road, monitor, recorder
    ecu: str        # the controller's
    link: str       # the veth end in ``host``: taking it down cuts the link


def ip(*args, ns: str | None = None, check: bool = True) -> subprocess.CompletedProcess:
    cmd = (['ip', 'netns', 'exec', ns] if ns else []) + ['ip', *args]
    return subprocess.run(cmd, check=check, capture_output=True, text=True)


def unavailable() -> str | None:
    """Why namespaces cannot be made here (None: they can be tried)."""
    if os.geteuid() != 0:
        return 'needs root'
    if shutil.which('ip') is None:
        return 'needs iproute2 (ip)'
    return None


def make(tag: str) -> Hosts:
    """The two namespaces and the pair, named after ``tag``; subprocess.CalledProcessError if refused."""
    h = Hosts(f'susp_host_{tag}', f'susp_ecu_{tag}', f'vsh{tag}')
    peer = f'vec{tag}'
    ip('netns', 'add', h.host)
    try:
        ip('netns', 'add', h.ecu)
        ip('link', 'add', h.link, 'type', 'veth', 'peer', 'name', peer)
        ip('link', 'set', h.link, 'netns', h.host)
        ip('link', 'set', peer, 'netns', h.ecu)
        for ns, dev, addr in ((h.host, h.link, '198.18.0.1/30'), (h.ecu, peer, '198.18.0.2/30')):
            ip('addr', 'add', addr, 'dev', dev, ns=ns)
            ip('link', 'set', dev, 'up', ns=ns)
            ip('link', 'set', 'lo', 'up', ns=ns)
            ip('route', 'add', 'default', 'dev', dev, ns=ns)     # multicast discovery goes over the pair
    except subprocess.CalledProcessError:
        remove(h)
        raise
    return h


def remove(h: Hosts):
    ip('netns', 'del', h.host, check=False)       # removes the veth pair with it
    ip('netns', 'del', h.ecu, check=False)


def set_link(h: Hosts, up: bool, inside: bool = False):
    """Take the link up or down (``inside``: this process runs in ``h.host`` already)."""
    ip('link', 'set', h.link, 'up' if up else 'down', ns=None if inside else h.host)
