# pushlog_msgs/msg/TrialEvent: one event of a pushing experiment.
#
# Published on /pushlog/events by the recorder and the executor. A log without these
# events is still a valid pushlog input (ingest segments pushes from the data), but with
# them ingest groups trials by configuration without clustering.
uint8 TRIAL_START=0
uint8 PUSH_START=1
uint8 PUSH_END=2
uint8 AT_REST=3
uint8 TRIAL_END=4
uint8 TRIAL_ABORTED=5

std_msgs/Header header   # stamp: when it happened; frame_id: the object's frame
uint8 kind               # one of the constants above
string object            # the object's name (its tf frame), e.g. "chair"
int32 configuration      # push configuration id, -1 if none
int32 trial              # trial index within the log, -1 if none
string detail            # free text, e.g. the reason of an aborted trial
