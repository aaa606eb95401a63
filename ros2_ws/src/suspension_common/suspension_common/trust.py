"""A subscription's trust boundary inside a node: the pure SourceGuard fed with the node's graph and
the subscription's matched-publisher count (source_guard.py says how a message is judged)."""
from __future__ import annotations

import time

from .source_guard import UNKNOWN, SourceGuard

NAME_WAIT = 0.1     # [s] how long a message whose lone publisher is not named yet waits for the name
GRAPH_EVERY = 0.01  # [s] at most this often the graph is read again because the matched count disagrees with it


def publisher_endpoints(node, topic: str) -> tuple[list[str], list[str]]:
    """The publishers on ``topic`` as the graph knows them now: their nodes' fully qualified names (UNKNOWN
    for an endpoint whose node is not discovered yet) and, in the same order, their endpoint GIDs (hex)."""
    infos = node.get_publishers_info_by_topic(topic)
    return ([UNKNOWN if i.node_name == UNKNOWN else f'{i.node_namespace.rstrip("/")}/{i.node_name}' for i in infos],
            [bytes(i.endpoint_gid).hex() for i in infos])


class TopicSource:
    def __init__(self, node, subscription, source_node: str):
        """``source_node``: the one node allowed to publish, by its name in ``node``'s namespace."""
        self.node, self.sub = node, subscription
        self.guard = SourceGuard(subscription.topic_name, f'{node.get_namespace().rstrip("/")}/{source_node}')
        self.pending: list = []     # messages whose lone publisher the graph did not name yet
        self.next_refresh = self.next_error = 0.0      # [s, monotonic] the graph re-read and the error logged
        self.refresh()

    def admit(self, msg) -> list:
        """The messages to take now: the pending ones and ``msg`` when trusted; none else (``msg`` kept
        while pending, everything dropped when refused). For topics whose messages come only once."""
        v = self.verdict()
        if v == 'pending' or (v == 'refused' and self.guard.contested()):
            # kept until one endpoint alone claims the source (its killed predecessor's lease ended): it comes once
            self.pending.append(msg)
            return []
        out, self.pending = (self.pending + [msg] if v == 'trusted' else []), []
        return out

    def flush(self) -> list:
        """The pending messages, once the graph names their publisher as the source (from a timer, which
        also reads the graph again)."""
        self.refresh()
        if not self.pending or self.guard.verdict(self.sub.get_publisher_count()) != 'trusted':
            return []
        out, self.pending = self.pending, []
        return out

    def refresh(self):
        """Read the graph again (the node calls it from a timer too: identities can change at equal counts)."""
        self.guard.set_graph(*publisher_endpoints(self.node, self.guard.topic))

    def trusted(self) -> bool:
        """May the message just taken count? Logs a throttled error naming the intruders when refused."""
        return self.verdict() == 'trusted'

    def verdict(self) -> str:
        """'trusted', 'pending' (its lone publisher not named yet: keep it for later) or 'refused'."""
        g, matched = self.guard, self.sub.get_publisher_count()
        if g.needs_graph(matched) and time.monotonic() >= self.next_refresh:
            # The graph read again, but not for every message of a flood: an unnamed match is refused meanwhile
            # (the count alone says so), and the node's 0.2 s timer reads the graph too.
            self.next_refresh = time.monotonic() + GRAPH_EVERY
            self.refresh()
        v = g.verdict(matched)
        # A lone publisher not named yet: node names travel on a topic of their own and follow within
        # milliseconds; the discovery threads fill the graph while this callback waits (start-up only).
        end = time.monotonic() + NAME_WAIT
        while v == 'pending' and time.monotonic() < end:
            time.sleep(0.002)
            self.refresh()
            v = g.verdict(matched)
        if v != 'refused':
            return v
        now = time.monotonic()
        if now >= self.next_error:      # throttled here: the text is built once a second, not per message
            self.next_error = now + 1.0
            who = ', '.join(g.intruders(matched)) or 'nobody'
            self.node.get_logger().error(f'refusing {g.topic}: published by {who}, not only by {g.source} '
                                         f'({g.refused} messages refused)')
        return v

    def intruders(self) -> list[str]:
        """The other publishers now (the graph read again)."""
        self.refresh()
        return self.guard.intruders(self.sub.get_publisher_count())

    def status_values(self) -> dict:
        """What a diagnostics status reports of this topic."""
        g = self.guard
        return {f'refused_untrusted {g.topic}': g.refused, f'intruders {g.topic}': ' '.join(g.last_intruders)}
