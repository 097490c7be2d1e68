"""A worker serving a pipelining client (issue 17, item 4): it draws the next request while
its encode stage encodes and sends the one before. What must hold is what a client sees:
every reply complete, in request order, with the bytes the same requests get one at a time,
and an error or a deadline in the middle of a pipeline answered in its place."""

from wire import HUGE, HUGE_TIMEOUT_MS, request

BAD_SHADERS = {"vertex": "#version 330\nvoid main() { gl_Position = vec4(0); }",
               "fragment": "#version 330\nout vec4 c;\nvoid main() { c = vec4(1) oops; }"}


def scene(i):
    """Requests that differ in size and colour, so that a reply with another's image shows."""
    side = 48 + 16 * (i % 3)
    return {"width": side, "height": side + 8 * (i % 2), "background": [0.1 * (i % 5), 0.2, 0.3],
            "objects": [{"mesh": {"primitive": "sphere", "slices": 12 + i, "stacks": 8}}]}


def pipeline():
    """(id, framed request, expected error code or None), errors of both layers among them."""
    items = [(i, request(i, scene(i)), None) for i in range(10)]
    items.insert(3, ("shader", request("shader", shaders=BAD_SHADERS), "shader_compile"))
    items.insert(6, ("cmp", request("cmp", op="compare", reference={"msaa": 4}), None))
    items.insert(8, ("invalid", request("invalid", scene(0), width=0), "invalid_request"))
    return items


def test_pipelined_replies_are_complete_in_order_with_the_same_bytes(serve):
    items = pipeline()
    s = serve("--workers", "1")
    alone = {}
    for id_, data, _ in items:  # one at a time: nothing overlaps
        r = s.call(data)
        alone[id_] = r.blobs
    s.send(b"".join(data for _, data, _ in items) * 2)  # all of them, twice, back to back
    replies = s.replies(2 * len(items))
    assert [r.id for r in replies] == [id_ for id_, _, _ in items] * 2
    for r, (id_, _, code) in zip(replies, items * 2):
        assert r.code == code, r.header
        assert r.blobs == alone[id_], id_
        if code is None:
            assert r.blobs and all(r.blobs), id_
    assert len({r.header["stats"]["worker_pid"] for r in replies if r.ok}) == 1
    s.close_stdin()
    assert s.wait() == 0, s.stderr()


def test_a_deadline_in_a_pipeline_keeps_its_place(serve):
    s = serve("--workers", "1", "--timeout-ms", str(HUGE_TIMEOUT_MS))
    warm = s.call(request("warm"))
    assert warm.ok
    pid = warm.header["stats"]["worker_pid"]
    # "before" is being encoded when "huge" starts to draw; "huge" runs past its deadline.
    s.send(request("before") + request("huge", HUGE) + request("after") + request("last"))
    replies = s.replies(4)
    assert [r.id for r in replies] == ["before", "huge", "after", "last"]
    assert [r.code for r in replies] == [None, "timeout", None, None]
    assert replies[0].blobs == warm.blobs
    assert replies[0].header["stats"]["worker_pid"] == pid
    assert replies[2].header["stats"]["worker_pid"] != pid  # the stuck worker was replaced
    s.close_stdin()
    assert s.wait() == 0, s.stderr()
