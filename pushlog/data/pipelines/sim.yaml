# Topic map for logs written by pushlog's recorder (and the sample logs): the canonical topics.
# Copy and edit it for a real robot's logs; see README "Topic maps".
topics:
  frame: map
  robot: {tf: [map, base_link]}
  object: {name: chair, tf: [map, chair]}
  command: {topic: /cmd_vel}
  events: {topic: /pushlog/events}
