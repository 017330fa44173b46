"""File I/O at the edge of skinbake: images (OpenImageIO), meshes (trimesh), atomic writes."""
