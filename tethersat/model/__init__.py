"""The physics: parameters and their schema, the frame, the atmospheres, the one transcription
of the equations (kernel), the paper's notation (dynamics) and the reel."""
