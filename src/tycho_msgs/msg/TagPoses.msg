# Every tag one camera saw in one image, in the arena frame: published by the transformer once per
# tracker frame (none seen: an empty list), beside the per-tag epuck_<j>/odom topics.
# header.stamp: the image's stamp; header.frame_id: the arena frame (odom).
Header header
TagPose[] tags
