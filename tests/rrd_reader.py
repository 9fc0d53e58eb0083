"""Reading a .rrd back in tests, with rerun's own reader (rerun.chunk.RrdReader) and pyarrow."""

import pathlib

import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader


def entity_paths(rrd_path: pathlib.Path) -> set[str]:
    """Every entity path that has data in the file."""
    return {chunk.entity_path for chunk in RrdReader(str(rrd_path)).stream()}


def recording_ids(rrd_path: pathlib.Path) -> set[str]:
    return {str(entry.recording_id) for entry in RrdReader(str(rrd_path)).recordings()}


def timeline_range_ns(rrd_path: pathlib.Path, timeline: str = "sim_time") -> tuple[int, int]:
    """The smallest and largest time of `timeline` over all chunks that carry it."""
    lo, hi = np.iinfo(np.int64).max, np.iinfo(np.int64).min
    for chunk in RrdReader(str(rrd_path)).stream():
        batch = chunk.to_record_batch()
        if timeline in batch.schema.names:
            times = batch.column(timeline).cast(pa.int64()).to_numpy(zero_copy_only=False)
            if len(times):
                lo, hi = min(lo, int(times.min())), max(hi, int(times.max()))
    return lo, hi


def read_component(rrd_path: pathlib.Path, entity: str, component: str,
                   timeline: str | None = None) -> tuple[np.ndarray, list]:
    """(times in ns sorted, rows) of one entity's component; times are empty for static data."""
    times: list[int] = []
    rows: list = []
    for chunk in RrdReader(str(rrd_path)).stream().filter(content=entity, components=component):
        batch = chunk.to_record_batch()
        if component not in batch.schema.names:
            continue
        rows += batch.column(component).to_pylist()
        if timeline is not None and timeline in batch.schema.names:
            times += batch.column(timeline).cast(pa.int64()).to_pylist()
    if timeline is not None and len(times) == len(rows):
        order = np.argsort(times, kind="stable")
        return np.asarray(times, dtype=np.int64)[order], [rows[i] for i in order]
    return np.asarray(times, dtype=np.int64), rows


def timelines(rrd_path: pathlib.Path) -> set[str]:
    """Every timeline the recording's chunks carry (log_time too, when the SDK added it)."""
    return {name for chunk in RrdReader(str(rrd_path)).stream() for name in chunk.timeline_names}


def active_blueprint(rrd_path: pathlib.Path) -> dict[tuple[str, str], list]:
    """{(entity, component): rows} of the blueprint sent last, the one a viewer opening the file shows."""
    reader = RrdReader(str(rrd_path))
    stores = []
    for store in reader.blueprints():
        chunks = list(reader.stream(store=store))
        sent_ns = max(max(chunk.to_record_batch().column("log_time").cast(pa.int64()).to_pylist()) for chunk in chunks)
        stores.append((sent_ns, chunks))
    _, chunks = max(stores, key=lambda entry: entry[0])
    components: dict[tuple[str, str], list] = {}
    for chunk in chunks:
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if ":" in name:
                components.setdefault((chunk.entity_path, name), []).extend(batch.column(name).to_pylist())
    return components


def rows_on_timeline(rrd_path: pathlib.Path, entity: str, component: str, timeline: str) -> tuple[np.ndarray, list]:
    """(times in ns sorted, rows) of the rows logged on `timeline` only: no static rows, no other timeline's."""
    times: list[int] = []
    rows: list = []
    for chunk in RrdReader(str(rrd_path)).stream().filter(content=entity, components=component):
        batch = chunk.to_record_batch()
        if component in batch.schema.names and timeline in chunk.timeline_names:
            rows += batch.column(component).to_pylist()
            times += batch.column(timeline).cast(pa.int64()).to_pylist()
    order = np.argsort(times, kind="stable")
    return np.asarray(times, dtype=np.int64)[order], [rows[i] for i in order]
