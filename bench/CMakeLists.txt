# Google Benchmark targets, one per room.
