<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <ReactiveSequence>
      <eats/>
      <Delay delay_msec="10"><eat/></Delay>
      <Timeout msec="150"><eat/></Timeout>
      <RetryUntilSuccessful num_attempts="{tries}"><eat/></RetryUntilSuccessful>
      <Parallel success_count="1" failure_count="1"><fed/><eat/></Parallel>
      <eat model="x"/>
      <SubTree ID="bad name"/>
    </ReactiveSequence>
  </BehaviorTree>
</root>
