"""Expert-rating tables: blinded clips and assignments, ratings, the unblinding key, aggregation."""
