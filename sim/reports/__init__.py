"""The generated documents: the benchmarks (docs/benchmarks.md) and the sphere study
(docs/sphere.md)."""
