"""Trust boundary of one subscribed topic: its messages count only while the configured node is the
only publisher on it (pure, no rclpy: the node feeds it the graph and the matched count).

rclpy gives no publisher identity with each message, so every message is judged by the state of the
topic when it is taken: the subscription's count of matched publishers (DDS matches a writer before
any of its data reaches the reader) against the publishers the graph names. A publisher the graph
does not name yet (matched count above the graph's) or names as another node makes the topic
untrusted: every message is refused, whoever sent it, until the intruder is gone. No window opens
while graph information propagates: an unidentified match is refused too, except that a lone
publisher whose node the graph does not name yet (a start-up race: node names travel on a topic of
their own) leaves its messages *pending*: the node may keep them and take them once the graph names
that publisher as the source (a transient-local backlog such as the road preview comes only once).
"""
from __future__ import annotations

from typing import Sequence

UNKNOWN = '_NODE_NAME_UNKNOWN_'      # rmw's name for an endpoint whose node is not discovered yet


class SourceGuard:
    def __init__(self, topic: str, source: str):
        """``topic``: its fully qualified name; ``source``: the allowed node, fully qualified ('/halfcar_sim')."""
        self.topic = topic
        self.source = source
        self.publishers: list[str] = []     # fully qualified node names, as the graph has them
        self.refused = 0
        self.last_intruders: list[str] = []   # the last ones seen (kept after they left)

    def set_graph(self, publishers: Sequence[str]):
        """The publishers the graph names on the topic now (fully qualified node names)."""
        self.publishers = sorted(publishers)

    def intruders(self, matched: int) -> list[str]:
        """Who else publishes: named nodes, and 'unidentified' for matched publishers the graph does not name."""
        out = sorted({p if p != UNKNOWN else 'unidentified' for p in self.publishers if p != self.source})
        if matched > len(self.publishers):
            out.append('unidentified')
        return out

    def verdict(self, matched: int) -> str:
        """'trusted', 'pending' (the lone publisher is not named yet) or 'refused' (counted) for a message
        taken now."""
        if matched >= 1 and matched <= len(self.publishers) and all(p == self.source for p in self.publishers):
            return 'trusted'
        if matched == 1 and all(p == UNKNOWN for p in self.publishers):
            return 'pending'
        self.refused += 1
        self.last_intruders = self.intruders(matched) or self.last_intruders
        return 'refused'

    def trusted(self, matched: int) -> bool:
        """May a message taken now count? (a pending one does not, and is not counted as refused)"""
        return self.verdict(matched) == 'trusted'

    def needs_graph(self, matched: int) -> bool:
        """The matched count disagrees with the graph: refresh the graph before judging."""
        return matched != len(self.publishers)
