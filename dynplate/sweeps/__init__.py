"""Orchestration over many scenes: sweep files, their points run on Dask, gathered as NetCDF."""
