"""The result directory format, both directions: metrics.json, timeseries.parquet, log.mcap."""
