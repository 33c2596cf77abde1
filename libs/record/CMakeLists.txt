# armada_record: MCAP writer and reader (owned by the MCAP work; placeholder).
