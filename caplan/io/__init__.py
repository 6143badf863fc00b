"""File formats, read and written at the edges (the CLI, the benchmarks), never by the core.

``movingai`` (``.map`` / ``.scen``), ``mapf`` (MovingAI MAPF ``.scen`` files: many agents),
``rosmap`` (ROS map_server YAML + image), ``esri`` (ESRI ASCII grids), ``geotiff`` (GeoTIFF
rasters, the ``geo`` extra) and ``exports`` (results as JSON, CSV, GeoJSON and ROS paths).
The service reads no files: it takes inline arrays.
"""

__all__: list[str] = []
