"""Read-outs of results: elastic constants and peaks, the Hoek–Brown envelope, the Brazilian
crack initiation and failure scenario."""
