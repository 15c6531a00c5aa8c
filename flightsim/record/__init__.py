"""Recording: telemetry (Arrow stream, compacted to Parquet) and Rerun (.rrd, live viewer)."""
