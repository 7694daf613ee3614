<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <ReactiveSequence>
      <ReactiveFallback>
        <close_to y="cow"/>
        <chase x="cow"/>
      </ReactiveFallback>
      <ReactiveFallback>
        <far_from x="fire" y="cow"/>
        <escape x="frie"/>
      </ReactiveFallback>
      <not_hungry x="cow"/>
    </ReactiveSequence>
  </BehaviorTree>
</root>
