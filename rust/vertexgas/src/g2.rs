//! Pair correlation g2(h) of points in a periodic parallelogram (the force-space box).
