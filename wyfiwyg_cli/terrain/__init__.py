"""The ground under a shot: elevation files read into a regular grid in the shot's local ENU frame.

Readers: SRTM tiles (`srtm`: `.hgt`, `.hgt.zip`, 1 and 3 arc-second, by hand), GeoTIFF elevation
models in any CRS (`geotiff`: rasterio windows, pyproj transforms), and folders of them mixed
(`load`: the finest files first, coarser ones filling the rest). The model (`model`) is what the rest
of the program sees. Stands on `base` alone; rasterio and pyproj load only when a GeoTIFF is read.

    from wyfiwyg_cli.terrain.load import load_terrain
    from wyfiwyg_cli.terrain.model import Extent, Terrain

    terrain = load_terrain(path, origin, Extent(east_min, east_max, north_min, north_max))
    terrain = load_terrain(path, origin, Extent.around(e, n, margin=500.0), spacing=None,
                           vertical_error_m=None)
    terrain.height(e, n)       # ground, m AMSL: arrays (broadcast) or floats, bilinear between nodes
    terrain.gradient(e, n)     # (dh/de, dh/dn), the exact derivative of that bilinear patch
    terrain.covers(e, n)       # booleans: on the grid (height and gradient are exit 2 off it)
    terrain.sha256             # hex: a plan's record of the files (see Terrain.sha256), computed on demand
    terrain.files              # TerrainFile(path, size, mtime_ns) of each file that gave a height
    terrain.vertical_error_m   # the source's own error: SRTM 16 m; a GeoTIFF's is unknown: 16 m too
    terrain.description        # one line: the files, the spacing, the area and the heights
    terrain.spacing, terrain.east0, terrain.north0, terrain.heights   # the grid itself (read-only)
    Terrain.from_grid(heights, spacing, east0, north0)   # synthetic ground, for tests

Frames and units. `e`, `n` are metres east and north of `origin` (the shot's ENU frame, as
`base.geo` converts it); heights are metres above mean sea level, as `origin.alt` is (SRTM's are above
the EGM96 geoid, Copernicus's EGM2008, a national DTM's its own datum: within a metre or so of each
other, and never ellipsoidal heights, which this cannot tell). The height above the ground of an ENU
point is `origin_alt + up - terrain.height(e, n)`; this ignores the Earth's curvature under the flat
ENU frame (the ground falls d^2 / 2R below it: 0.7 m at 3 km, 2 m at 5 km, 8 m at 10 km), so it
understates the true height: safe for a clearance, not for a ceiling above the ground.

Sampling. `extent` is the area asked for in ENU metres (the caller adds its margins: the approach,
the return, a stage's reach); the grid's nodes are whole multiples of `spacing` from the origin and
bracket it. Every node is the bilinear interpolation of its file's four samples around it, so that a
query costs a few numpy gathers and no transform. The default spacing is a third of the finest
file's sample step, at least 1 m (25 m on 3" SRTM at 35 deg S, 8 m on 1"): at the tile's own samples
over 20 km around CMAC, where bilinear of bilinear rounds peaks off, resampling then errs by 0.5 m
rms, 1.8 m p99 and 5 m at most (at the source's own step it would err by 1.4, 5 and 16 m). A grid is
at most 16 M points (64 MB; a default spacing coarsens to fit, and says so in the description).

Memory and time. Only the samples under the area are read: an SRTM tile's rows (a zipped one is
inflated whole, 26 MB at most, to check its CRC), a GeoTIFF's window a band of whole block rows at a
time, so that a load holds the grid and a band or two, never the window; a window of more than 64 M
samples is read averaged over 2 x 2 (or more) samples. Measured (bench/bench_terrain.py): a 3" tile
0.04 s for 10 x 10 km, a 1" one 0.15-0.18 s; 3 x 3 km of a 1 GB GeoTIFF at 1 m 0.5 s and 70 MB beside
GDAL's own 30 MB. Loading a model once per shot and asking it many times is the intended use.

Errors (each an InputError, exit 2, naming the file): a name that is not a tile's, a size that is not
1201^2 or 3601^2 samples, a damaged zip, a GeoTIFF without a CRS or one rasterio cannot read, voids
(nodata) under the area, an area the files do not cover (naming its first uncovered corner), a query
off the grid (naming the point).
"""
