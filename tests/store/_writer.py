"""A child process that writes descriptions and prints each acknowledged one (tests/store).

Usage: python -m tests.store._writer URL LEARNER TAG N MODE [START_FILE]

MODE ``plain`` adds N descriptions; ``versioned`` adds each with ``expected_version``
and retries on :class:`StaleVersionError`. After each call returns, prints
``ack ID REQUEST_ID`` (flushed): what was acknowledged. At the end prints ``stale K``.
"""

from __future__ import annotations

import os
import sys
import time


def main() -> None:
    url, learner, tag, n, mode = sys.argv[1:6]
    start = sys.argv[6] if len(sys.argv) > 6 else None
    from langboot.store import StaleVersionError, TeachStore

    store = TeachStore.open(url)
    n_exp = store.learner(learner).n_experiences
    print("ready", flush=True)
    if start is not None:
        while not os.path.exists(start):
            time.sleep(0.002)
    stale = 0
    for i in range(int(n)):
        rid = f"{tag}-{i}"
        kwargs = {}
        while True:
            if mode == "versioned":
                kwargs["expected_version"] = store.learner(learner).version
            try:
                d = store.add_description(learner, 1 + i % n_exp, text=f"the robot grasps the box {tag} {i}",
                                          request_id=rid, **kwargs)
                break
            except StaleVersionError:
                stale += 1
        print(f"ack {d.id} {rid}", flush=True)
    print(f"stale {stale}", flush=True)
    store.close()


if __name__ == "__main__":
    main()
