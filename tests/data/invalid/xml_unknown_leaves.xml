<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <Condition ID="fedd"/>
      <eat/>
      <Action ID="sleep"/>
    </Sequence>
  </BehaviorTree>
</root>
