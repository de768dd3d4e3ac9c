# DEM unit tests
