"""What all three SAQ packages share, below each of them: the topic protocol
(``protocol``), the CDR codec of the lockstep messages (``cdr``), the ROS helpers every
node uses (``ros_support``), atomic file output (``atomic``) and the entry points'
deferred stop signals (``entry_points``).

It lives inside ``saq_plant`` because every package already depends on the plant's
distribution; nothing here imports the plant's node, core or model except the signal
table the protocol names its channels after.
"""
