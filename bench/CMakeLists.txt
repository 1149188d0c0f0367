# Benchmarks print figures; they are not timed tests. ./exotune bench runs them all.
