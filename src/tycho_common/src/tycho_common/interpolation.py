"""Another camera's tag poses at a given time: cameras are not synchronised, so a pose of one camera
is compared with another's interpolated between the two frames of that camera around its stamp."""
import bisect

MAX_FRAME_GAP = 0.1      # s: frames further apart than this (a frame was lost) are not interpolated between


def tags_at(stamp, frames, max_gap=MAX_FRAME_GAP):
    """{tag id: (x, y, ...)} of `frames` [(stamp, {id: (x, y, ...)})] (sorted by stamp) at `stamp`: the
    frame of that stamp, or the tags of both frames around it interpolated linearly (every value of
    the tuple); None without such frames at most `max_gap` apart."""
    k = bisect.bisect_left([f[0] for f in frames], stamp)
    if k < len(frames) and frames[k][0] == stamp:
        return dict(frames[k][1])
    if k == 0 or k == len(frames) or frames[k][0] - frames[k - 1][0] > max_gap:
        return None
    (t0, a), (t1, b) = frames[k - 1], frames[k]
    share = (stamp - t0) / (t1 - t0)
    return {j: tuple((1 - share) * u + share * v for u, v in zip(a[j], b[j])) for j in a if j in b}
