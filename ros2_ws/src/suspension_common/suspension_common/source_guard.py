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

Endpoints are counted, not names: the source publishes through one endpoint (``endpoints``), so a second
endpoint that claims the source's node name (anyone can name a node 'halfcar_sim') makes the topic
untrusted like any other intruder, and both endpoints are named by their GIDs. A node killed without
leaving the graph keeps its endpoint until DDS's lease ends (3 s with the shipped Fast DDS profile): a
source restarted within that time waits for it.
"""
from __future__ import annotations

from typing import Sequence

UNKNOWN = '_NODE_NAME_UNKNOWN_'      # rmw's name for an endpoint whose node is not discovered yet


class SourceGuard:
    def __init__(self, topic: str, source: str, endpoints: int = 1):
        """``topic``: its fully qualified name; ``source``: the allowed node, fully qualified ('/halfcar_sim');
        ``endpoints``: how many publishers the source has on the topic."""
        self.topic = topic
        self.source = source
        self.endpoints = int(endpoints)
        self.publishers: list[str] = []     # fully qualified node names, as the graph has them
        self.gids: list[str] = []           # the source's endpoints (GIDs, hex) when it has more than it may
        self.refused = 0
        self.last_intruders: list[str] = []   # the last ones seen (kept after they left)
        self._named_for: tuple = (None, None)  # (matched, publishers) that last_intruders was named for

    def set_graph(self, publishers: Sequence[str], gids: Sequence[str] | None = None):
        """The publishers the graph names on the topic now (fully qualified node names) and, in the same
        order, their endpoints' GIDs (hex strings) when known."""
        pairs = sorted(zip(publishers, gids if gids is not None else [''] * len(publishers)))
        self.publishers = [n for n, _ in pairs]
        claims = [g for n, g in pairs if n == self.source]
        self.gids = claims if len(claims) > self.endpoints else []

    def intruders(self, matched: int) -> list[str]:
        """Who else publishes: named nodes, 'unidentified' for matched publishers the graph does not name, and
        '<source> x N (GIDs)' when more endpoints claim the source's name than it has."""
        out = sorted({p if p != UNKNOWN else 'unidentified' for p in self.publishers if p != self.source})
        claims = self.publishers.count(self.source)
        if claims > self.endpoints:
            out.append(f'{self.source} x {claims} ({", ".join(g[:16] for g in self.gids) or "GIDs unknown"})')
        if matched > len(self.publishers):
            out.append('unidentified')
        return out

    def verdict(self, matched: int) -> str:
        """'trusted', 'pending' (the lone publisher is not named yet) or 'refused' (counted) for a message
        taken now."""
        if matched >= 1 and matched <= len(self.publishers) <= self.endpoints and \
                all(p == self.source for p in self.publishers):
            return 'trusted'
        if matched == 1 and all(p == UNKNOWN for p in self.publishers):
            return 'pending'
        self.refused += 1
        if (matched, self.publishers) != self._named_for:       # named again only when the graph changed
            self._named_for = (matched, list(self.publishers))
            self.last_intruders = self.intruders(matched) or self.last_intruders
        return 'refused'

    def contested(self) -> bool:
        """Refused only because more endpoints claim the source's name than it has (a source restarted while
        its killed predecessor's endpoint is still in the graph looks the same as an impostor)."""
        return bool(self.gids) and all(p == self.source for p in self.publishers)

    def trusted(self, matched: int) -> bool:
        """May a message taken now count? (a pending one does not, and is not counted as refused)"""
        return self.verdict(matched) == 'trusted'

    def needs_graph(self, matched: int) -> bool:
        """The matched count disagrees with the graph: refresh the graph before judging."""
        return matched != len(self.publishers)
