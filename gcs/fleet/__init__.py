"""Several vehicles flown at once: `treehop-gcs fly MAP --vehicles N` (deconflict.py plans, flight.py flies)."""
