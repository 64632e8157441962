# app: see the files beside this one.
