"""What a stage leaves for the user, engine-neutral: history and events as tables, CSV and HDF5, the
summary's headline, viewer meshes of the bodies, the bed's picture."""
