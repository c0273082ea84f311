# Benchmarks land with their measurements.
