# render: see the files beside this one.
