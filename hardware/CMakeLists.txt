# hardware: see the files beside this one.
