"""How to move: the planners (``registry``), their result types (``plan``), segments and their
diagnostics, verification; velocity control (``control``), the searches (``search``), time
along a plan (``timing``); the application around them (``app``)."""
